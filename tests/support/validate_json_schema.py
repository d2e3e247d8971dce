#!/usr/bin/python3
"""Validates JSON files against a JSON Schema with Debian's python3-jsonschema.

    validate_json_schema.py SCHEMA FILE...

Prints one line per violation, "FILE: /pointer/to/value: message", and exits 1 when there is
any; exits 2 when the schema itself is not a valid JSON Schema. The tests call it through
tests/support/json_schema.h; the Python client test imports errors().
"""
import json
import sys

import jsonschema


def errors(schema_path, path):
    """The violations of the file at `path` under the schema at `schema_path`, as strings."""
    with open(schema_path, encoding="utf-8") as f:
        schema = json.load(f)
    validator_class = jsonschema.validators.validator_for(schema)
    validator_class.check_schema(schema)
    try:
        with open(path, encoding="utf-8") as f:
            instance = json.load(f)
    except (OSError, ValueError) as e:
        return [f"{path}: not a JSON file: {e}"]
    out = []
    for e in sorted(validator_class(schema).iter_errors(instance), key=lambda e: [str(p) for p in e.absolute_path]):
        pointer = "/" + "/".join(str(p) for p in e.absolute_path)
        message = e.message if len(e.message) <= 300 else e.message[:300] + "..."
        out.append(f"{path}: {pointer}: {message}")
    return out


def main(argv):
    if len(argv) < 3:
        print("usage: validate_json_schema.py SCHEMA FILE...", file=sys.stderr)
        return 2
    try:
        found = [line for path in argv[2:] for line in errors(argv[1], path)]
    except jsonschema.exceptions.SchemaError as e:
        print(f"{argv[1]}: not a valid JSON Schema: {e.message}")
        return 2
    for line in found:
        print(line)
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
