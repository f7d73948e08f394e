"""/scene as Foxglove's foxglove.SceneUpdate: every robot a sphere (the leader larger, in orange,
with a label), the links as one LINE_LIST through the robots' positions, and optionally each
robot's sensing range. Broken links and violations get entities of their own that stay up for
`highlight` seconds. 2D runs lie at z = 0."""

from __future__ import annotations

import numpy as np
from foxglove.messages import (
    Color,
    CylinderPrimitive,
    Duration,
    KeyValuePair,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    TextPrimitive,
    Timestamp,
    Vector3,
)

from tether.monitor.log import records as r

SCENE = "/scene"
FRAME = "world"
ROBOT, LEADER, VIOLATOR = (
    Color(r=0.16, g=0.47, b=0.85, a=1.0),
    Color(r=1.0, g=0.55, b=0.0, a=1.0),
    Color(r=0.9, g=0.1, b=0.1, a=0.45),
)
LINK, BROKEN, RANGE = (
    Color(r=0.55, g=0.55, b=0.55, a=0.7),
    Color(r=0.95, g=0.1, b=0.1, a=1.0),
    Color(r=0.16, g=0.47, b=0.85, a=0.06),
)
TEXT = Color(r=0.1, g=0.1, b=0.1, a=1.0)
IDENTITY = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)


def _xyz(positions: np.ndarray) -> list[list[float]]:
    p = positions if positions.shape[1] == 3 else np.hstack([positions, np.zeros((len(positions), 1))])
    return np.round(p, 4).tolist()


def _stamp(ns: int) -> Timestamp:
    return Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def _pose(x: float, y: float, z: float) -> Pose:
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=IDENTITY)


def _balls(points: list[list[float]], size: float, color: Color) -> list[SpherePrimitive]:
    scale = Vector3(x=size, y=size, z=size)
    return [SpherePrimitive(pose=_pose(*p), size=scale, color=color) for p in points]


def _lines(points: list[list[float]], indices: list[int], thickness: float, color: Color) -> LinePrimitive:
    return LinePrimitive(
        type=LinePrimitiveLineType.LineList,
        pose=Pose(orientation=IDENTITY),
        thickness=thickness,
        scale_invariant=False,
        points=[Point3(x=x, y=y, z=z) for x, y, z in points],
        color=color,
        indices=indices,
    )


def _text(point: list[float], text: str, size: float) -> TextPrimitive:
    return TextPrimitive(
        pose=_pose(*point), billboard=True, font_size=size, scale_invariant=False, color=TEXT, text=text
    )


def _entity(ns: int, id_: str, lifetime: float = 0.0, metadata: dict | None = None, **primitives) -> SceneEntity:
    life = Duration(sec=int(lifetime), nsec=round((lifetime % 1) * 1e9))
    meta = [KeyValuePair(key=k, value=str(v)) for k, v in (metadata or {}).items()]
    return SceneEntity(
        timestamp=_stamp(ns), frame_id=FRAME, id=id_, lifetime=life, frame_locked=False, metadata=meta, **primitives
    )


class Scene:
    """Builds the /scene messages of one run."""

    def __init__(
        self, d_max: float, rids: list[str], ranges: bool = False, highlight: float = 1.0, radius: float = 0.5
    ):
        self.d_max, self.rids, self.ranges, self.highlight, self.radius = d_max, rids, ranges, highlight, radius

    def frame(self, ns: int, f: r.Frame) -> SceneUpdate:
        points = _xyz(f.positions)
        d = 2 * self.radius
        followers = points if f.leader < 0 else points[: f.leader] + points[f.leader + 1 :]
        meta = {"tick": f.tick, "robots": len(points), "links": len(f.pairs)}
        entities = [
            _entity(
                ns,
                "robots",
                metadata=meta,
                spheres=_balls(followers, d, ROBOT),
                lines=[_lines(points, f.pairs.ravel().tolist(), 0.06, LINK)],
            )
        ]
        if f.leader >= 0:
            x, y, z = points[f.leader]
            entities.append(
                _entity(
                    ns,
                    "leader",
                    metadata={"rid": self.rids[f.leader]},
                    spheres=_balls([points[f.leader]], 1.6 * d, LEADER),
                    texts=[_text([x, y, z + 1.5 * d], f"leader {self.rids[f.leader]}", 1.2)],
                )
            )
        if self.ranges:
            reach = 2 * self.d_max
            if f.positions.shape[1] == 3:
                entities.append(_entity(ns, "ranges", spheres=_balls(points, reach, RANGE)))
            else:
                size = Vector3(x=reach, y=reach, z=0.01)
                entities.append(
                    _entity(
                        ns,
                        "ranges",
                        cylinders=[
                            CylinderPrimitive(pose=_pose(*p), size=size, bottom_scale=1.0, top_scale=1.0, color=RANGE)
                            for p in points
                        ],
                    )
                )
        return SceneUpdate(entities=entities)

    def broken(self, ns: int, b: r.Broken) -> SceneUpdate:
        """The links that broke in the step that led to `tick`, drawn between their ends now."""
        ends = _xyz(b.positions[b.pairs.ravel()])
        names = ", ".join(f"{self.rids[i]}-{self.rids[j]}" for i, j in b.pairs[:20].tolist())
        return SceneUpdate(
            entities=[
                _entity(
                    ns,
                    f"broken/{b.tick}",
                    self.highlight,
                    {"tick": b.tick, "links": names},
                    lines=[_lines(ends, [], 0.3, BROKEN)],
                )
            ]
        )

    def violation(self, ns: int, v: r.Offence) -> SceneUpdate | None:
        """A robot whose commanded step exceeded its bound, ringed in red."""
        if v.position is None:
            return None
        [point] = _xyz(v.position[None])
        d = 4 * self.radius
        return SceneUpdate(
            entities=[
                _entity(
                    ns,
                    f"violation/{v.rid}/{v.tick}",
                    self.highlight,
                    {"tick": v.tick, "rid": v.rid, "length": f"{v.length:.6g}"},
                    spheres=_balls([point], d, VIOLATOR),
                    texts=[_text([point[0], point[1], point[2] + d], f"{v.rid} over bound", 1.0)],
                )
            ]
        )
