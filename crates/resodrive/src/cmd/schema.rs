//! `resodrive schema [--markdown]`: the JSON Schema of stage files, or the reference page.

use resodrive::core::Error;

/// Arguments of `resodrive schema`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print the Markdown reference (docs/stage-reference.md) instead of the JSON Schema.
    #[arg(long)]
    pub markdown: bool,
}

/// Runs `resodrive schema`.
pub fn run(args: Args) -> Result<(), Error> {
    if args.markdown {
        crate::outln!(
            "{}",
            resodrive::stage::json_schema::reference_markdown().trim_end()
        )?;
        return Ok(());
    }
    super::common::print_json(&resodrive::stage::json_schema::stage_schema())
}
