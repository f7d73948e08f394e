"""Foxglove's rules for typing a `json` channel from its `jsonschema` schema (its
parseJsonSchema): the root and every nested object have `type: object` and `properties`; every
property has one of the types boolean, string, number, integer, object, array (no `null`, no
type lists) or is a `oneOf` of numeric constants (an enum); array items are never arrays."""

TYPES = {"boolean", "string", "number", "integer", "object", "array"}


def problems(schema: dict, path: str = "") -> list[str]:
    found = []
    if schema.get("type") != "object" or not isinstance(schema.get("properties"), dict):
        return [f"{path or 'root'}: not an object with properties"]
    for name, field in schema["properties"].items():
        where = f"{path}.{name}" if path else name
        if "oneOf" in field:
            if not all(isinstance(alt.get("const"), int) for alt in field["oneOf"]):
                found.append(f"{where}: oneOf alternatives must be numeric constants")
            continue
        kind = field.get("type")
        if not isinstance(kind, str) or kind not in TYPES:
            found.append(f"{where}: unsupported type {kind!r}")
        elif kind == "object":
            found += problems(field, where)
        elif kind == "array":
            items = field.get("items", {})
            if items.get("type") == "object":
                found += problems(items, where + "[]")
            elif items.get("type") not in TYPES - {"object", "array"}:
                found.append(f"{where}: unsupported array item type {items.get('type')!r}")
        if kind == "string" and field.get("contentEncoding") not in (None, "base64"):
            found.append(f"{where}: unsupported contentEncoding")
    return found
