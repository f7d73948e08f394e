"""/scene as Foxglove's foxglove.SceneUpdate, in protobuf bytes: every robot a sphere (the leader larger, in orange,
with a label), the links as one LINE_LIST through the robots' positions, and optionally each robot's sensing range.
Broken links and violations get entities of their own that stay up for `highlight` seconds. 2D runs lie at z = 0.

What grows with the robots is built from numpy, not one typed message per robot: each sphere, cylinder and line
point is one fixed-size record (the typed API's encoding, every coordinate present) tiled with the coordinates
written in. The rest is typed and encoded; protobuf fields concatenate, so the pieces join into one message."""

from __future__ import annotations

import numpy as np
from foxglove.messages import (
    Color,
    CylinderPrimitive,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    Quaternion,
    SpherePrimitive,
    TextPrimitive,
    Vector3,
)

from tether.monitor.log import proto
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
ENTITIES, SPHERES, CYLINDERS, LINES, POINTS, INDICES, TEXTS = 2, 9, 10, 11, 5, 8, 13  # field numbers
_PRIMITIVES = (("spheres", SPHERES), ("cylinders", CYLINDERS), ("lines", LINES), ("texts", TEXTS))  # in number order
MARK = (1.0625, 2.0625, 3.0625)  # a template's position, found again by its bytes


def _flat(parts) -> list:
    return [q for p in parts for q in (p if isinstance(p, list) else [p])]


def _field(number: int, *parts) -> list:
    """A length-delimited field whose body is `parts` (bytes-like, or lists of them): its pieces, to join once."""
    flat = _flat(parts)
    return [proto.varint(number << 3 | 2) + proto.varint(sum(len(q) for q in flat)), *flat]


class _Tiles:
    """Field `number` holding `message` once per row of an (n, 3) array, each row's x, y, z in place of MARK."""

    def __init__(self, number: int, message):
        self.record = b"".join(_field(number, message.encode()))
        mark = Vector3(x=MARK[0], y=MARK[1], z=MARK[2]).encode()  # x, y, z: each a key and 8 bytes
        at = self.record.find(mark)
        if at < 0 or self.record.count(mark) != 1:
            raise ValueError("the template's position is not where it can be written")
        offsets = [at + 1, at + 10, at + 19]
        self.dtype = np.dtype({"names": list("xyz"), "formats": ["<f8"] * 3, "offsets": offsets, "itemsize": len(self)})

    def __len__(self) -> int:
        return len(self.record)

    def __call__(self, xyz: np.ndarray) -> bytearray:
        out = bytearray(self.record) * len(xyz)
        rows = np.frombuffer(out, dtype=self.dtype)
        rows["x"], rows["y"], rows["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
        return out


def _xyz(positions: np.ndarray) -> np.ndarray:
    """(n, 3) rounded positions, z = 0 in 2D, -0.0 as 0.0 (as the typed encoder, which omits it, reads back)."""
    p = np.zeros((len(positions), 3))
    np.round(positions, 4, out=p[:, : positions.shape[1]])
    p += 0.0
    return p


def _pose(x: float, y: float, z: float) -> Pose:
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=IDENTITY)


def _ball(point, size: float, color: Color) -> SpherePrimitive:
    return SpherePrimitive(pose=_pose(*point), size=Vector3(x=size, y=size, z=size), color=color)


def _cylinder(point, size: Vector3) -> CylinderPrimitive:
    return CylinderPrimitive(pose=_pose(*point), size=size, bottom_scale=1.0, top_scale=1.0, color=RANGE)


def _line(thickness: float, color: Color, points: list[Point3] | None = None) -> LinePrimitive:
    return LinePrimitive(
        type=LinePrimitiveLineType.LineList,
        pose=Pose(orientation=IDENTITY),
        thickness=thickness,
        scale_invariant=False,
        points=points or [],
        color=color,
    )


def _text(point, text: str, size: float) -> TextPrimitive:
    return TextPrimitive(
        pose=_pose(*point), billboard=True, font_size=size, scale_invariant=False, color=TEXT, text=text
    )


def _entity(ns: int, id_: str, lifetime: float = 0.0, metadata: dict | None = None, tiled=(), **primitives) -> list:
    """One SceneUpdate.entities field: the entity's own fields (timestamp, frame, id, lifetime,
    metadata; frame_locked false), its typed `primitives`, then `tiled` (encoded fields) appended."""
    sec, nsec = divmod(ns, 1_000_000_000)
    life = proto.uint(1, int(lifetime)) + proto.uint(2, round((lifetime % 1) * 1e9))
    head = [
        proto.message(1, proto.uint(1, sec) + proto.uint(2, nsec)),
        _FRAME_ID,
        proto.length(3, id_.encode()),
        proto.message(4, life),
        *(
            proto.message(6, proto.length(1, k.encode()) + proto.length(2, str(v).encode()))
            for k, v in (metadata or {}).items()
        ),
    ]
    typed = [_field(number, p.encode()) for name, number in _PRIMITIVES for p in primitives.get(name, ())]
    return _field(ENTITIES, *head, *typed, *tiled)


_FRAME_ID = proto.length(2, FRAME.encode())


class Scene:
    """Builds the /scene messages of one run, as protobuf bytes."""

    def __init__(
        self, d_max: float, rids: list[str], ranges: bool = False, highlight: float = 1.0, radius: float = 0.5
    ):
        self.d_max, self.rids, self.ranges, self.highlight, self.radius = d_max, rids, ranges, highlight, radius
        d, reach = 2 * radius, 2 * d_max
        self._robot = _Tiles(SPHERES, _ball(MARK, d, ROBOT))
        self._point = _Tiles(POINTS, Point3(x=MARK[0], y=MARK[1], z=MARK[2]))
        self._links = _line(0.06, LINK).encode()
        self._reach = _Tiles(SPHERES, _ball(MARK, reach, RANGE))
        self._disc = _Tiles(CYLINDERS, _cylinder(MARK, Vector3(x=reach, y=reach, z=0.01)))

    def frame(self, ns: int, f: r.Frame) -> bytes:
        xyz = _xyz(f.positions)
        d = 2 * self.radius
        indices = np.ascontiguousarray(f.pairs, dtype="<u4").tobytes()
        line = _field(LINES, self._links, self._point(xyz), _field(INDICES, indices) if indices else [])
        meta = {"tick": f.tick, "robots": len(xyz), "links": len(f.pairs)}
        spheres = self._robot(xyz)
        if f.leader >= 0:  # the leader's sphere is its own entity's
            del spheres[f.leader * len(self._robot) : (f.leader + 1) * len(self._robot)]
        entities = [_entity(ns, "robots", metadata=meta, tiled=[spheres, line])]
        if f.leader >= 0:
            x, y, z = xyz[f.leader].tolist()
            rid = f.rid or self.rids[f.leader]
            entities.append(
                _entity(
                    ns,
                    "leader",
                    metadata={"rid": rid},
                    spheres=[_ball((x, y, z), 1.6 * d, LEADER)],
                    texts=[_text((x, y, z + 1.5 * d), f"leader {rid}", 1.2)],
                )
            )
        if self.ranges:
            tiles = self._reach if f.positions.shape[1] == 3 else self._disc
            entities.append(_entity(ns, "ranges", tiled=[tiles(xyz)]))
        return b"".join(_flat(entities))

    def broken(self, ns: int, b: r.Broken) -> bytes:
        """The links that broke in the step that led to `tick`, drawn between their ends now."""
        ends = [Point3(x=x, y=y, z=z) for x, y, z in _xyz(b.positions[b.pairs.ravel()]).tolist()]
        names = ", ".join(f"{self.rids[i]}-{self.rids[j]}" for i, j in b.pairs[:20].tolist())
        meta = {"tick": b.tick, "links": names}
        return b"".join(_entity(ns, f"broken/{b.tick}", self.highlight, meta, lines=[_line(0.3, BROKEN, ends)]))

    def violation(self, ns: int, v: r.Offence) -> bytes | None:
        """A robot whose commanded step exceeded its bound, ringed in red."""
        if v.position is None:
            return None
        x, y, z = _xyz(v.position[None])[0].tolist()
        d = 4 * self.radius
        entity = _entity(
            ns,
            f"violation/{v.rid}/{v.tick}",
            self.highlight,
            {"tick": v.tick, "rid": v.rid, "length": f"{v.length:.6g}"},
            spheres=[_ball((x, y, z), d, VIOLATOR)],
            texts=[_text((x, y, z + d), f"{v.rid} over bound", 1.0)],
        )
        return b"".join(entity)
