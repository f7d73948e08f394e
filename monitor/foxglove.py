"""The two Foxglove well-known schemas the log uses, `foxglove.SceneUpdate` and `foxglove.Log`, as
JSON schemas with Foxglove's field names, required lists and enums (foxglove-sdk
schemas/jsonschema), built from their shared parts. Foxglove decodes a `json` channel by these."""

from __future__ import annotations

SCENE_UPDATE_NAME = "foxglove.SceneUpdate"
LOG_NAME = "foxglove.Log"

LINE_STRIP, LINE_LOOP, LINE_LIST = 0, 1, 2
UNKNOWN, DEBUG, INFO, WARNING, ERROR, FATAL = 0, 1, 2, 3, 4, 5


def _object(title: str, description: str, properties: dict, required: list[str] | None = None) -> dict:
    return {"title": title, "description": description, "type": "object", "properties": properties,
            "required": list(properties) if required is None else required}


def _numbers(title: str, description: str, names: str) -> dict:
    return _object(title, description, {n: {"type": "number"} for n in names})


def _enum(title: str, description: str, values: list[tuple[str, int]]) -> dict:
    return {"title": title, "description": description,
            "oneOf": [{"title": name, "const": value} for name, value in values]}


def _array(items: dict, description: str) -> dict:
    return {"type": "array", "items": items, "description": description}


TIME = {"type": "object", "title": "time", "description": "Timestamp",
        "properties": {"sec": {"type": "integer", "minimum": 0},
                       "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}
DURATION = {"type": "object", "title": "duration", "description": "Duration (0: until replaced or deleted)",
            "properties": {"sec": {"type": "integer"},
                           "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}
VECTOR3 = _numbers("foxglove.Vector3", "A vector in 3D space", "xyz")
POINT3 = _numbers("foxglove.Point3", "A point in 3D space", "xyz")
QUATERNION = _numbers("foxglove.Quaternion", "Orientation in 3D space", "xyzw")
POSE = _object("foxglove.Pose", "A position and orientation", {"position": VECTOR3, "orientation": QUATERNION})
COLOR = _numbers("foxglove.Color", "A color in RGBA format (each 0 to 1)", "rgba")
KEY_VALUE = _object("foxglove.KeyValuePair", "A key with its value",
                    {"key": {"type": "string"}, "value": {"type": "string"}})
INDICES = _array({"type": "integer", "minimum": 0}, "Indices into `points` and `colors`")

ARROW = _object("foxglove.ArrowPrimitive", "An arrow", {
    "pose": POSE, "shaft_length": {"type": "number"}, "shaft_diameter": {"type": "number"},
    "head_length": {"type": "number"}, "head_diameter": {"type": "number"}, "color": COLOR})
CUBE = _object("foxglove.CubePrimitive", "A cube or rectangular prism", {"pose": POSE, "size": VECTOR3, "color": COLOR})
SPHERE = _object("foxglove.SpherePrimitive", "A sphere or ellipsoid", {"pose": POSE, "size": VECTOR3, "color": COLOR})
CYLINDER = _object("foxglove.CylinderPrimitive", "A cylinder, elliptic cylinder or truncated cone", {
    "pose": POSE, "size": VECTOR3, "bottom_scale": {"type": "number"}, "top_scale": {"type": "number"},
    "color": COLOR})
LINE = _object("foxglove.LinePrimitive", "Points connected by lines", {
    "type": _enum("foxglove.LineType", "Drawing primitive to use for lines",
                  [("LINE_STRIP", LINE_STRIP), ("LINE_LOOP", LINE_LOOP), ("LINE_LIST", LINE_LIST)]),
    "pose": POSE, "thickness": {"type": "number"}, "scale_invariant": {"type": "boolean"},
    "points": _array(POINT3, "Points along the line"), "color": COLOR,
    "colors": _array(COLOR, "Per-point colors"), "indices": INDICES})
TRIANGLES = _object("foxglove.TriangleListPrimitive", "A set of triangles", {
    "pose": POSE, "points": _array(POINT3, "Vertices, as triples"), "color": COLOR,
    "colors": _array(COLOR, "Per-vertex colors"), "indices": INDICES})
TEXT = _object("foxglove.TextPrimitive", "A text label", {
    "pose": POSE, "billboard": {"type": "boolean"}, "font_size": {"type": "number"},
    "scale_invariant": {"type": "boolean"}, "color": COLOR, "text": {"type": "string"}})
MODEL = _object("foxglove.ModelPrimitive", "A 3D model", {
    "pose": POSE, "scale": VECTOR3, "color": COLOR, "override_color": {"type": "boolean"},
    "url": {"type": "string"}, "media_type": {"type": "string"},
    "data": {"type": "string", "contentEncoding": "base64"}})

ENTITY = _object("foxglove.SceneEntity", "A visual element in a 3D scene", {
    "timestamp": TIME, "frame_id": {"type": "string"}, "id": {"type": "string"}, "lifetime": DURATION,
    "frame_locked": {"type": "boolean"}, "metadata": _array(KEY_VALUE, "Additional metadata"),
    "arrows": _array(ARROW, "Arrow primitives"), "cubes": _array(CUBE, "Cube primitives"),
    "spheres": _array(SPHERE, "Sphere primitives"), "cylinders": _array(CYLINDER, "Cylinder primitives"),
    "lines": _array(LINE, "Line primitives"), "triangles": _array(TRIANGLES, "Triangle list primitives"),
    "texts": _array(TEXT, "Text primitives"), "models": _array(MODEL, "Model primitives")})
DELETION = _object("foxglove.SceneEntityDeletion", "Command to remove previously published entities", {
    "timestamp": TIME,
    "type": _enum("foxglove.SceneEntityDeletionType", "Type of deletion", [("MATCHING_ID", 0), ("ALL", 1)]),
    "id": {"type": "string"}})

SCENE_UPDATE_SCHEMA = _object(SCENE_UPDATE_NAME, "An update to the entities displayed in a 3D scene", {
    "deletions": _array(DELETION, "Scene entities to delete"),
    "entities": _array(ENTITY, "Scene entities to add or replace")})

LOG_SCHEMA = _object(LOG_NAME, "A log message", {
    "timestamp": TIME,
    "level": _enum("foxglove.LogLevel", "Log level", [("UNKNOWN", UNKNOWN), ("DEBUG", DEBUG), ("INFO", INFO),
                                                       ("WARNING", WARNING), ("ERROR", ERROR), ("FATAL", FATAL)]),
    "message": {"type": "string"}, "name": {"type": "string"}, "file": {"type": "string"},
    "line": {"type": "integer", "minimum": 0}})


def stamp(ns: int) -> dict:
    """A Foxglove `time` from nanoseconds."""
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def log(ns: int, level: int, message: str, name: str) -> dict:
    return {"timestamp": stamp(ns), "level": level, "message": message, "name": name, "file": "", "line": 0}
