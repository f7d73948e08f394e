"""The Foxglove layout shipped in docs/ points at what the monitor records."""

import json
from pathlib import Path

from tether.monitor.log import tether_pb2, world
from tether.monitor.log.events import EVENTS
from tether.monitor.log.scene import SCENE

LAYOUT = Path(__file__).resolve().parents[2] / "docs" / "foxglove" / "tether-layout.json"


def panels(kind):
    config = json.loads(LAYOUT.read_text())["configById"]
    return [c for key, c in config.items() if key.split("!")[0] == kind]


def leaves(node):
    return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])


def test_the_layout_shows_the_scene_the_plots_and_the_events():
    layout = json.loads(LAYOUT.read_text())
    assert sorted(leaves(layout["layout"])) == sorted(layout["configById"])
    assert panels("3D")[0]["topics"] == {SCENE: {"visible": True}}
    paths = [p["value"] for plot in panels("Plot") for p in plot["paths"]]
    assert {"/monitor/connectivity.links", "/monitor/connectivity.lambda2", "/monitor/connectivity.leader_lag"} <= set(
        paths
    )
    fields = set(tether_pb2.Connectivity.DESCRIPTOR.fields_by_name)
    assert all(p.split(".", 1)[0] == world.CONNECTIVITY and p.split(".", 1)[1] in fields for p in paths)
    assert panels("RosOut")[0]["topicToRender"] == EVENTS
