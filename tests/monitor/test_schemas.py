"""Every schema the log uses opens in Foxglove (its typing rules) and validates what the monitor
writes; /scene carries the fields Foxglove requires of a SceneUpdate."""

import json

import jsonschema
import numpy as np
import pytest
from foxglove_rules import problems
from monitor.scene import Scene
from protobuf_mirror import decode, message_class

from monitor import foxglove, mirror, schemas
from tether.wire import Reading

ALL = [
    foxglove.SCENE_UPDATE_SCHEMA,
    foxglove.LOG_SCHEMA,
    schemas.STATE_SCHEMA,
    schemas.CONNECTIVITY_SCHEMA,
    schemas.VIOLATION_SCHEMA,
    mirror.STATUS_SCHEMA,
    mirror.STATS_SCHEMA,
]  # JSON; the per-robot mirror is protobuf
ENTITY_FIELDS = {
    "timestamp",
    "frame_id",
    "id",
    "lifetime",
    "frame_locked",
    "metadata",
    "arrows",
    "cubes",
    "spheres",
    "cylinders",
    "lines",
    "triangles",
    "texts",
    "models",
}


@pytest.mark.parametrize("schema", ALL, ids=lambda s: s["title"])
def test_every_schema_is_valid_and_typable_by_foxglove(schema):
    jsonschema.Draft202012Validator.check_schema(schema)
    assert problems(schema) == []


def test_foxglove_rules_catch_what_foxglove_rejects():
    assert problems({"type": "object", "properties": {"a": {"type": ["array", "null"]}}})
    assert problems({"type": "object", "properties": {"a": {"type": "array", "items": {"type": "array"}}}})
    assert problems({"type": "object", "properties": {"a": {"type": "object"}}})


def test_well_known_names():
    assert foxglove.SCENE_UPDATE_SCHEMA["title"] == "foxglove.SceneUpdate"
    assert foxglove.LOG_SCHEMA["title"] == "foxglove.Log"
    entity = foxglove.SCENE_UPDATE_SCHEMA["properties"]["entities"]["items"]
    assert set(entity["required"]) == ENTITY_FIELDS
    line = entity["properties"]["lines"]["items"]
    assert {a["title"]: a["const"] for a in line["properties"]["type"]["oneOf"]} == {
        "LINE_STRIP": 0,
        "LINE_LOOP": 1,
        "LINE_LIST": 2,
    }
    levels = foxglove.LOG_SCHEMA["properties"]["level"]["oneOf"]
    assert [a["title"] for a in levels] == ["UNKNOWN", "DEBUG", "INFO", "WARNING", "ERROR", "FATAL"]


def scene_messages(dim):
    rng = np.random.default_rng(dim)
    positions = rng.uniform(-20, 20, (12, dim))
    pairs = np.array([[0, 1], [1, 2], [3, 7]])
    scene = Scene(13.0, [f"r{i:03d}" for i in range(12)], ranges=True)
    ns = 1_700_000_000_123_456_789
    return positions, [
        scene.frame(ns, 5, positions, 2, pairs, dim),
        scene.broken(ns, 5, positions, np.array([[4, 5], [6, 9]])),
        scene.violation(ns, 5, 3, positions[3], 0.75),
    ]


@pytest.mark.parametrize("dim", [2, 3])
def test_scene_updates_validate_and_carry_the_fields_foxglove_requires(dim):
    positions, payloads = scene_messages(dim)
    validator = jsonschema.Draft202012Validator(foxglove.SCENE_UPDATE_SCHEMA)
    entities = {}
    for payload in payloads:
        message = json.loads(payload)
        validator.validate(message)
        for e in message["entities"]:
            assert set(e) >= ENTITY_FIELDS and e["frame_id"] == "world"
            assert e["timestamp"] == {"sec": 1_700_000_000, "nsec": 123_456_789}
            entities[e["id"]] = e
    robots = entities["robots"]
    assert len(robots["spheres"]) == 11 and len(entities["leader"]["spheres"]) == 1  # the leader apart
    assert entities["leader"]["spheres"][0]["color"] != robots["spheres"][0]["color"]
    links = robots["lines"][0]
    assert links["type"] == foxglove.LINE_LIST and links["indices"] == [0, 1, 1, 2, 3, 7]
    assert len(links["points"]) == 12
    z = [p["z"] for p in links["points"]]
    if dim == 2:
        assert z == [0] * 12
    else:
        np.testing.assert_allclose(z, positions[:, 2], atol=1e-4)
    key = "spheres" if dim == 3 else "cylinders"
    assert len(entities["ranges"][key]) == 12 and entities["ranges"][key][0]["size"]["x"] == 26
    broken = entities["broken/5"]
    assert broken["lifetime"]["sec"] == 1 and len(broken["lines"][0]["points"]) == 4
    assert "violation/r003/5" in entities and "r003" in entities["violation/r003/5"]["texts"][0]["text"]


def test_the_mirror_schemas_are_protobuf_descriptors_of_the_wire_fields():
    from google.protobuf import descriptor_pb2

    fields = {}
    for schema in (mirror.READING_SCHEMA, mirror.COMMAND_SCHEMA):
        assert message_class(schema["title"], schema["data"]).DESCRIPTOR.full_name == schema["title"]
        (file,) = descriptor_pb2.FileDescriptorSet.FromString(schema["data"]).file
        assert file.syntax == "proto3" and f"{file.package}.{file.message_type[0].name}" == schema["title"]
        fields[schema["title"]] = {f.name: (f.number, f.type, f.label) for f in file.message_type[0].field}
    double, repeated, optional = 1, 3, 1  # FieldDescriptor.TYPE_DOUBLE, LABEL_REPEATED, LABEL_OPTIONAL
    assert fields["tether.Reading"] == {
        "tick": (1, 4, optional),
        "dim": (2, 13, optional),
        "ranges": (3, double, repeated),
        "bearings": (4, double, repeated),
        "goal": (5, double, repeated),
    }
    assert fields["tether.Command"] == {
        "tick": (1, 4, optional),
        "step": (2, double, repeated),
        "length": (3, double, optional),
        "agent": (4, 9, optional),
    }
    assert all(s["encoding"] == "protobuf" for s in (mirror.READING_SCHEMA, mirror.COMMAND_SCHEMA))


def reading_of(message: bytes) -> dict:
    return decode(mirror.READING_SCHEMA["title"], mirror.READING_SCHEMA["data"], message)


@pytest.mark.parametrize("tick, neighbours, dim, goal", [(0, 0, 2, False), (12, 7, 2, True), (2**40, 5, 3, False)])
def test_mirror_messages_carry_the_wire_values_exactly(tick, neighbours, dim, goal):
    from tether.wire import Command, Reading

    rng = np.random.default_rng(neighbours)
    reading = Reading(
        tick,
        dim,
        rng.uniform(0, 13, neighbours) * 10.0 ** rng.integers(-6, 3, neighbours),
        rng.uniform(-np.pi, np.pi, (neighbours, dim - 1)),
        rng.normal(size=dim) if goal else None,
    )
    data = reading_of(mirror.reading_proto(reading))
    assert int(data["tick"]) == tick and data["dim"] == dim
    assert data["ranges"] == reading.ranges.tolist() and data["bearings"] == reading.bearings.ravel().tolist()
    assert data["goal"] == (reading.goal.tolist() if goal else [])
    command = Command(tick, np.array([3e-7, -0.25, 1.5][:dim]), 'a"b é')
    data = decode(mirror.COMMAND_SCHEMA["title"], mirror.COMMAND_SCHEMA["data"], mirror.command_proto(command))
    assert int(data["tick"]) == tick and data["agent"] == 'a"b é' and data["step"] == command.step.tolist()
    assert data["length"] == pytest.approx(np.linalg.norm(command.step), rel=1e-15)


def test_a_batch_of_readings_is_mirrored_byte_for_byte_as_each_alone():
    from world.model import initial, observation, setup

    from tether.scenario import resolve
    from tether.wire.batch import decode_readings, encode_readings

    for name in ("paper", "paper-3d"):
        scenario = resolve(name)
        world = setup(scenario)
        sensed = observation(world, initial(scenario, world))
        obs = sensed.observation
        payloads = encode_readings(7, scenario.dim, obs.offsets, obs.ranges, obs.bearings, sensed.goal, world.leader)
        rows = decode_readings(
            payloads + [Reading(8, scenario.dim, np.zeros(0), np.zeros((0, scenario.dim - 1))).encode()], scenario.dim
        )
        which = [b for b in range(len(rows.ticks)) if b % 3 != 1 or b == world.leader]
        assert world.leader in which
        mirrored = mirror.readings_proto(rows, which)
        assert mirrored == [mirror.reading_proto(rows.reading(b)) for b in which]
        leader = reading_of(mirrored[which.index(world.leader)])
        assert leader["goal"] == rows.goals[world.leader].tolist() and len(leader["ranges"]) > 0


def test_each_frame_draws_the_links_of_its_own_tick():
    scene = Scene(13.0, [f"r{i:03d}" for i in range(4)])
    positions = np.arange(8.0).reshape(4, 2)
    ticks = [
        np.array([[0, 1], [1, 2]]),
        np.array([[0, 1], [1, 2]]),
        np.array([[2, 3]]),
        np.zeros((0, 2), int),
        np.array([[0, 1], [1, 2]]),
    ]
    for tick, pairs in enumerate(ticks):
        frame = json.loads(scene.frame(tick, tick, positions, -1, pairs, 2))
        (robots,) = [e for e in frame["entities"] if e["id"] == "robots"]
        assert robots["lines"][0]["indices"] == pairs.ravel().tolist()
