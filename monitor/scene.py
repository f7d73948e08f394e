"""`/scene` as foxglove.SceneUpdate JSON: every robot a sphere (the leader larger, in orange, with
a label), the links as one LINE_LIST indexing the robots' positions, and optionally each robot's
sensing range. Broken links and violations get entities of their own that stay up for
`highlight` seconds. 2D runs lie at z = 0. Text is built from templates over plain lists: O(N + L)."""

from __future__ import annotations

import json

import numpy as np

from monitor.foxglove import LINE_LIST, stamp

FRAME = "world"
ROBOT, LEADER, VIOLATOR = (0.16, 0.47, 0.85, 1.0), (1.0, 0.55, 0.0, 1.0), (0.9, 0.1, 0.1, 0.45)
LINK, BROKEN, RANGE = (0.55, 0.55, 0.55, 0.7), (0.95, 0.1, 0.1, 1.0), (0.16, 0.47, 0.85, 0.06)
IDENTITY = '{"x":0,"y":0,"z":0,"w":1}'
ORIGIN = '{"position":{"x":0,"y":0,"z":0},"orientation":' + IDENTITY + '}'


def _color(rgba) -> str:
    return '{"r":%g,"g":%g,"b":%g,"a":%g}' % rgba


def _size(x: float, y: float, z: float) -> str:
    return '{"x":%g,"y":%g,"z":%g}' % (x, y, z)


def _xyz(points: list) -> list[str]:
    """Each point as a Point3/Vector3's JSON text."""
    return ['{"x":%.4f,"y":%.4f,"z":%.4f}' % tuple(p) for p in points]


def _balls(xyz: list[str], size: str, color: str, extra: str = "") -> str:
    """Spheres (or, with `extra` = the scales, cylinders) centred on the points `xyz` (_xyz's text)."""
    tail = ',"orientation":' + IDENTITY + '},"size":' + size + extra + ',"color":' + color + '}'
    return ",".join(['{"pose":{"position":' + point + tail for point in xyz])


def _lines(xyz: list[str], indices: str, thickness: float, color: str) -> str:
    """A LINE_LIST through the points `xyz`; `indices`: the JSON list of point indices ("[]": in order)."""
    return ('{"type":%d,"pose":%s,"thickness":%g,"scale_invariant":false,"points":[%s],"color":%s,'
            '"colors":[],"indices":%s}' % (LINE_LIST, ORIGIN, thickness, ",".join(xyz), color, indices))


def _text(point, text: str, size: float) -> str:
    return ('{"pose":{"position":{"x":%.4f,"y":%.4f,"z":%.4f},"orientation":%s},"billboard":true,'
            '"font_size":%g,"scale_invariant":false,"color":%s,"text":%s}'
            % (*point, IDENTITY, size, _color((0.1, 0.1, 0.1, 1.0)), json.dumps(text)))


def entity(ns: int, id_: str, lifetime: float = 0.0, metadata: dict | None = None, **primitives: str) -> str:
    """One SceneEntity; `primitives` maps a field (spheres, lines, ...) to its items' JSON text."""
    life = {"sec": int(lifetime), "nsec": int((lifetime % 1) * 1e9)}
    meta = [{"key": k, "value": str(v)} for k, v in (metadata or {}).items()]
    fields = {k: f"[{primitives.get(k, '')}]" for k in
              ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models")}
    return ('{"timestamp":%s,"frame_id":"%s","id":%s,"lifetime":%s,"frame_locked":false,"metadata":%s,%s}'
            % (json.dumps(stamp(ns)), FRAME, json.dumps(id_), json.dumps(life), json.dumps(meta),
               ",".join(f'"{k}":{v}' for k, v in fields.items())))


def update(entities: list[str]) -> bytes:
    return ('{"deletions":[],"entities":[%s]}' % ",".join(entities)).encode()


def as_3d(positions: np.ndarray) -> np.ndarray:
    if positions.shape[1] == 3:
        return positions
    return np.hstack([positions, np.zeros((len(positions), 1))])


class Scene:
    """Builds the /scene messages of one run."""

    def __init__(self, d_max: float, rids: list[str], ranges: bool = False, highlight: float = 1.0,
                 radius: float = 0.5):
        self.d_max, self.rids, self.ranges, self.highlight, self.radius = d_max, rids, ranges, highlight, radius
        self.links = (np.zeros((0, 2), dtype=np.int64), "[]")  # the last frame's links and their indices' JSON
        self.numbers = [str(i) for i in range(len(rids))]  # each robot's index as JSON text

    def _indices(self, pairs: np.ndarray) -> str:
        """The links' LINE_LIST indices as JSON, reused while the links stay the same (most ticks)."""
        if not np.array_equal(pairs, self.links[0]):
            self.links = (pairs.copy(), "[" + ",".join([self.numbers[i] for i in pairs.ravel().tolist()]) + "]")
        return self.links[1]

    def frame(self, ns: int, tick: int, positions: np.ndarray, leader: int, pairs: np.ndarray, dim: int) -> bytes:
        p = as_3d(positions)
        points = np.round(p, 4).tolist()
        xyz = _xyz(points)
        d = 2 * self.radius
        followers = xyz if leader < 0 else xyz[:leader] + xyz[leader + 1:]
        meta = {"tick": tick, "robots": len(points), "links": len(pairs)}
        parts = [entity(ns, "robots", metadata=meta, spheres=_balls(followers, _size(d, d, d), _color(ROBOT)),
                        lines=_lines(xyz, self._indices(pairs), 0.06, _color(LINK)))]
        if leader >= 0:
            top = [points[leader][0], points[leader][1], points[leader][2] + 1.5 * d]
            parts.append(entity(ns, "leader", metadata={"rid": self.rids[leader]},
                                spheres=_balls([xyz[leader]], _size(1.6 * d, 1.6 * d, 1.6 * d), _color(LEADER)),
                                texts=_text(top, f"leader {self.rids[leader]}", 1.2)))
        if self.ranges:
            r = 2 * self.d_max
            shape = _size(r, r, r) if dim == 3 else _size(r, r, 0.01)
            key = "spheres" if dim == 3 else "cylinders"
            items = _balls(xyz, shape, _color(RANGE), "" if dim == 3 else ',"bottom_scale":1,"top_scale":1')
            parts.append(entity(ns, "ranges", **{key: items}))
        return update(parts)

    def broken(self, ns: int, tick: int, positions: np.ndarray, broken: np.ndarray) -> bytes:
        """The links that broke in the step that led to `tick`, drawn between their ends now."""
        p = np.round(as_3d(positions), 4)
        ends = p[broken.ravel()].tolist()
        names = ", ".join(f"{self.rids[i]}-{self.rids[j]}" for i, j in broken[:20].tolist())
        return update([entity(ns, f"broken/{tick}", self.highlight, {"tick": tick, "links": names},
                              lines=_lines(_xyz(ends), "[]", 0.3, _color(BROKEN)))])

    def violation(self, ns: int, tick: int, robot: int, position: np.ndarray, length: float) -> bytes:
        """A robot whose commanded step at `tick` exceeded its bound, ringed in red."""
        point = np.round(as_3d(position[None]), 4).tolist()
        d = 4 * self.radius
        label = [point[0][0], point[0][1], point[0][2] + d]
        return update([entity(ns, f"violation/{self.rids[robot]}/{tick}", self.highlight,
                              {"tick": tick, "rid": self.rids[robot], "length": f"{length:.6g}"},
                              spheres=_balls(_xyz(point), _size(d, d, d), _color(VIOLATOR)),
                              texts=_text(label, f"{self.rids[robot]} over bound", 1.0))])
