"""The Foxglove layout shipped in docs/ points at what the monitor records."""

import json
from pathlib import Path

from monitor import schemas

LAYOUT = Path(__file__).resolve().parents[2] / "docs" / "foxglove" / "tether-layout.json"


def panels(kind):
    config = json.loads(LAYOUT.read_text())["configById"]
    return [c for key, c in config.items() if key.split("!")[0] == kind]


def leaves(node):
    return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])


def test_the_layout_shows_the_scene_the_plots_and_the_events():
    layout = json.loads(LAYOUT.read_text())
    assert sorted(leaves(layout["layout"])) == sorted(layout["configById"])
    assert panels("3D")[0]["topics"] == {schemas.SCENE_TOPIC: {"visible": True}}
    paths = [p["value"] for plot in panels("Plot") for p in plot["paths"]]
    assert "/monitor/connectivity.links" in paths and "/monitor/connectivity.lambda2" in paths
    fields = schemas.CONNECTIVITY_SCHEMA["properties"]
    assert all(p.split(".", 1)[0] == schemas.CONNECTIVITY_TOPIC and p.split(".", 1)[1] in fields for p in paths)
    assert panels("RosOut")[0]["topicToRender"] == schemas.EVENTS_TOPIC
