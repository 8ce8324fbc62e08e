"""Validate stage files against a JSON Schema (draft 07), as an editor would.

    validate_stage.py SCHEMA.json STAGE.toml...

Prints a JSON object: each stage file's validation errors (a list of "path: message"),
empty when the file is valid. Exit 3 if the `jsonschema` package is missing.
"""

import json
import sys
import tomllib

try:
    import jsonschema
except ImportError:
    print("the `jsonschema` package is missing (tools/test installs it)", file=sys.stderr)
    sys.exit(3)


def main() -> None:
    with open(sys.argv[1], encoding="utf-8") as f:
        schema = json.load(f)
    jsonschema.Draft7Validator.check_schema(schema)
    validator = jsonschema.Draft7Validator(schema)
    result = {}
    for path in sys.argv[2:]:
        with open(path, "rb") as f:
            stage = tomllib.load(f)
        result[path] = [
            "/".join(str(p) for p in e.absolute_path) + ": " + e.message
            for e in validator.iter_errors(stage)
        ]
    print(json.dumps(result))


if __name__ == "__main__":
    main()
