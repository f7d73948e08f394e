"""Every schema the log uses opens in Foxglove (its typing rules) and validates what the monitor
writes; /scene carries the fields Foxglove requires of a SceneUpdate."""

import json

import jsonschema
import numpy as np
import pytest

from foxglove_rules import problems
from tether.wire import Reading
from monitor import foxglove, mirror, schemas
from monitor.scene import Scene

ALL = [foxglove.SCENE_UPDATE_SCHEMA, foxglove.LOG_SCHEMA, schemas.STATE_SCHEMA, schemas.CONNECTIVITY_SCHEMA,
       schemas.VIOLATION_SCHEMA, mirror.READING_SCHEMA, mirror.COMMAND_SCHEMA, mirror.STATUS_SCHEMA,
       mirror.STATS_SCHEMA]
ENTITY_FIELDS = {"timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata", "arrows", "cubes", "spheres",
                 "cylinders", "lines", "triangles", "texts", "models"}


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
    assert {a["title"]: a["const"] for a in line["properties"]["type"]["oneOf"]} == \
        {"LINE_STRIP": 0, "LINE_LOOP": 1, "LINE_LIST": 2}
    levels = foxglove.LOG_SCHEMA["properties"]["level"]["oneOf"]
    assert [a["title"] for a in levels] == ["UNKNOWN", "DEBUG", "INFO", "WARNING", "ERROR", "FATAL"]


def scene_messages(dim):
    rng = np.random.default_rng(dim)
    positions = rng.uniform(-20, 20, (12, dim))
    pairs = np.array([[0, 1], [1, 2], [3, 7]])
    scene = Scene(13.0, [f"r{i:03d}" for i in range(12)], ranges=True)
    ns = 1_700_000_000_123_456_789
    return positions, [scene.frame(ns, 5, positions, 2, pairs, dim),
                       scene.broken(ns, 5, positions, np.array([[4, 5], [6, 9]])),
                       scene.violation(ns, 5, 3, positions[3], 0.75)]


@pytest.mark.parametrize("dim", [2, 3])
def test_scene_updates_validate_and_carry_the_fields_foxglove_requires(dim):
    positions, payloads = scene_messages(dim)
    validator = jsonschema.Draft202012Validator(foxglove.SCENE_UPDATE_SCHEMA)
    entities = {}
    for payload in payloads:
        message = json.loads(payload)
        validator.validate(message)
        for e in message["entities"]:
            assert ENTITY_FIELDS <= set(e) and e["frame_id"] == "world"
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


@pytest.mark.parametrize("neighbours, dim, goal", [(0, 2, False), (7, 2, True), (5, 3, False)])
def test_mirror_messages_validate_and_carry_the_wire_values(neighbours, dim, goal):
    from tether.wire import Command, Reading

    rng = np.random.default_rng(neighbours)
    reading = Reading(12, dim, rng.uniform(0, 13, neighbours) * 10.0 ** rng.integers(-6, 3, neighbours),
                      rng.uniform(-np.pi, np.pi, (neighbours, dim - 1)), rng.normal(size=dim) if goal else None)
    data = json.loads(mirror.reading_json(reading))
    jsonschema.validate(data, mirror.READING_SCHEMA)
    assert data["tick"] == 12 and data["dim"] == dim
    np.testing.assert_allclose(data["ranges"], reading.ranges, rtol=10.0 ** (1 - mirror.DIGITS))
    np.testing.assert_allclose(data["bearings"], reading.bearings.ravel(), rtol=10.0 ** (1 - mirror.DIGITS))
    assert len(data["goal"]) == (dim if goal else 0)
    command = Command(12, np.array([3e-7, -0.25, 1.5][:dim]), "a\"b")
    data = json.loads(mirror.command_json(command))
    jsonschema.validate(data, mirror.COMMAND_SCHEMA)
    assert data["agent"] == "a\"b"
    assert data["length"] == pytest.approx(np.linalg.norm(command.step), rel=1e-8)
    np.testing.assert_allclose(data["step"], command.step, rtol=10.0 ** (1 - mirror.DIGITS))


def test_a_batch_of_readings_is_mirrored_byte_for_byte_as_each_alone():
    from tether.scenario import resolve
    from tether.wire.batch import decode_readings, encode_readings
    from world.model import initial, observation, setup

    for name in ("paper", "paper-3d"):
        scenario = resolve(name)
        world = setup(scenario)
        sensed = observation(world, initial(scenario, world))
        obs = sensed.observation
        payloads = encode_readings(7, scenario.dim, obs.offsets, obs.ranges, obs.bearings, sensed.goal, world.leader)
        rows = decode_readings(payloads + [Reading(8, scenario.dim, np.zeros(0), np.zeros((0, scenario.dim - 1))).encode()],
                               scenario.dim)
        which = [b for b in range(len(rows.ticks)) if b % 3 != 1 or b == world.leader]
        assert world.leader in which
        assert mirror.readings_json(rows, which) == [mirror.reading_json(rows.reading(b)) for b in which]
