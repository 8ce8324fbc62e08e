//! The JSON Schema of stage files, assembled from the plugins linked into a build.
//!
//! A plugin table (`[axis.drive]`, `[axis.friction]`, …) is an internally tagged trait
//! object: its `type` names a registered plugin and the other keys are that plugin's. Each
//! plugin registers its part once, beside its `#[typetag::serde(name = …)]`, with
//! [`register_plugin_schema!`](crate::register_plugin_schema); the trait crate's
//! `JsonSchema` for `Box<dyn Trait>` is then [`plugin_family_schema`], a `oneOf` over every
//! plugin of that family with `type` as the discriminating constant. The registry is the
//! linker's (`inventory`, as typetag's own), so a plugin crate needs no central list.

use schemars::{Schema, SchemaGenerator};
use serde_json::{Value, json};

pub use inventory;
pub use schemars;

/// One plugin's entry in the schema registry.
pub struct PluginSchema {
    /// The trait it implements: one of [`FAMILIES`].
    pub family: &'static str,
    /// Its `type` name in stage files (`"lugre"`, `"dsdf"`).
    pub type_name: &'static str,
    /// The schema of its table without `type` (an object schema with `properties`).
    pub schema: fn(&mut SchemaGenerator) -> Schema,
}

inventory::collect!(PluginSchema);

/// The plugin families, as [`PluginSchema::family`] names them, with the stage-file table
/// each fills.
pub const FAMILIES: [(&str, &str); 4] = [
    ("motor", "axis.motor"),
    ("drive", "axis.drive"),
    ("friction", "axis.friction, axis.guide_friction"),
    ("controller", "axis.controller"),
];

/// Registers `$ty` as the plugin `$name` of `$family` (`"motor"`, `"drive"`, `"friction"`,
/// `"controller"`); `$ty` must implement `schemars::JsonSchema`.
#[macro_export]
macro_rules! register_plugin_schema {
    ($family:literal, $name:literal, $ty:ty) => {
        $crate::schema::inventory::submit! {
            $crate::schema::PluginSchema {
                family: $family,
                type_name: $name,
                schema: |g| <$ty as $crate::schema::schemars::JsonSchema>::json_schema(g),
            }
        }
    };
}

/// Every registered plugin of `family`, sorted by type name.
pub fn plugins_of(family: &str) -> Vec<&'static PluginSchema> {
    let mut list: Vec<&'static PluginSchema> = inventory::iter::<PluginSchema>
        .into_iter()
        .filter(|p| p.family == family)
        .collect();
    list.sort_by_key(|p| p.type_name);
    list
}

/// One plugin's table schema with its `type` constant added (required, first).
pub fn plugin_table_schema(plugin: &PluginSchema, generator: &mut SchemaGenerator) -> Schema {
    let mut schema = (plugin.schema)(generator);
    let object = schema.ensure_object();
    let mut properties = serde_json::Map::new();
    properties.insert(
        "type".into(),
        json!({ "const": plugin.type_name, "description": format!("The {} plugin `{}`.", plugin.family, plugin.type_name) }),
    );
    if let Some(Value::Object(own)) = object.remove("properties") {
        properties.extend(own);
    }
    object.insert("type".into(), json!("object"));
    object.insert("properties".into(), Value::Object(properties));
    let mut required = vec![json!("type")];
    if let Some(Value::Array(own)) = object.remove("required") {
        required.extend(own);
    }
    object.insert("required".into(), Value::Array(required));
    object.insert("title".into(), json!(plugin.type_name));
    schema
}

/// The schema of a `family` table: one of its registered plugins, told apart by `type`.
pub fn plugin_family_schema(family: &str, generator: &mut SchemaGenerator) -> Schema {
    let branches: Vec<Value> = plugins_of(family)
        .into_iter()
        .map(|p| plugin_table_schema(p, generator).to_value())
        .collect();
    let names: Vec<&str> = plugins_of(family).iter().map(|p| p.type_name).collect();
    let schema = json!({
        "type": "object",
        "description": format!("A {family} plugin: `type` is one of {}.", names.join(", ")),
        "required": ["type"],
        "properties": { "type": { "enum": names } },
        "oneOf": branches,
    });
    Schema::try_from(schema).expect("an object is a schema")
}

/// `impl JsonSchema for Box<dyn $trait>` as the `oneOf` of the plugins of `$family`.
#[macro_export]
macro_rules! plugin_family_json_schema {
    ($trait:path, $family:literal) => {
        impl $crate::schema::schemars::JsonSchema for Box<dyn $trait> {
            fn schema_name() -> std::borrow::Cow<'static, str> {
                concat!($family, "_plugin").into()
            }
            fn json_schema(
                generator: &mut $crate::schema::schemars::SchemaGenerator,
            ) -> $crate::schema::schemars::Schema {
                $crate::schema::plugin_family_schema($family, generator)
            }
        }
    };
}
