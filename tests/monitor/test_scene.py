"""The /scene bytes decode, with the protobuf runtime and the SDK's own schema, to the message the
typed foxglove API builds: the reference below builds it one typed primitive per robot."""

import itertools

import numpy as np
import pytest
from foxglove.messages import (
    CylinderPrimitive,
    Duration,
    KeyValuePair,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    TextPrimitive,
    Timestamp,
    Vector3,
)
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.json_format import MessageToDict

from tether.monitor.log import records as r
from tether.monitor.log import scene as s

NS = 1_700_000_000_123_456_789
RIDS = [f"r{i:03d}" for i in range(50)]


def decoded(data: bytes) -> dict:
    schema = SceneUpdate.get_schema()
    pool = descriptor_pool.DescriptorPool()
    for file in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(file)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
    return MessageToDict(cls.FromString(data))


class Typed:
    """The scene as the typed API builds it (scene.py before it built bytes)."""

    def __init__(self, d_max, rids, ranges=False, highlight=1.0, radius=0.5):
        self.d_max, self.rids, self.ranges, self.highlight, self.radius = d_max, rids, ranges, highlight, radius

    @staticmethod
    def xyz(positions):
        p = positions if positions.shape[1] == 3 else np.hstack([positions, np.zeros((len(positions), 1))])
        return np.round(p, 4).tolist()

    @staticmethod
    def pose(x, y, z):
        return Pose(position=Vector3(x=x, y=y, z=z), orientation=s.IDENTITY)

    def balls(self, points, size, color):
        scale = Vector3(x=size, y=size, z=size)
        return [SpherePrimitive(pose=self.pose(*p), size=scale, color=color) for p in points]

    @staticmethod
    def lines(points, indices, thickness, color):
        return LinePrimitive(
            type=LinePrimitiveLineType.LineList,
            pose=Pose(orientation=s.IDENTITY),
            thickness=thickness,
            scale_invariant=False,
            points=[Point3(x=x, y=y, z=z) for x, y, z in points],
            color=color,
            indices=indices,
        )

    def text(self, point, text, size):
        return TextPrimitive(
            pose=self.pose(*point), billboard=True, font_size=size, scale_invariant=False, color=s.TEXT, text=text
        )

    @staticmethod
    def entity(ns, id_, lifetime=0.0, metadata=None, **primitives):
        life = Duration(sec=int(lifetime), nsec=round((lifetime % 1) * 1e9))
        meta = [KeyValuePair(key=k, value=str(v)) for k, v in (metadata or {}).items()]
        stamp = Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)
        return SceneEntity(
            timestamp=stamp, frame_id=s.FRAME, id=id_, lifetime=life, frame_locked=False, metadata=meta, **primitives
        )

    def frame(self, ns, f):
        points = self.xyz(f.positions)
        d = 2 * self.radius
        followers = points if f.leader < 0 else points[: f.leader] + points[f.leader + 1 :]
        meta = {"tick": f.tick, "robots": len(points), "links": len(f.pairs)}
        spheres, lines = self.balls(followers, d, s.ROBOT), [self.lines(points, f.pairs.ravel().tolist(), 0.06, s.LINK)]
        entities = [self.entity(ns, "robots", metadata=meta, spheres=spheres, lines=lines)]
        if f.leader >= 0:
            x, y, z = points[f.leader]
            label = self.text([x, y, z + 1.5 * d], f"leader {self.rids[f.leader]}", 1.2)
            leader = self.balls([points[f.leader]], 1.6 * d, s.LEADER)
            entities.append(
                self.entity(ns, "leader", metadata={"rid": self.rids[f.leader]}, spheres=leader, texts=[label])
            )
        if self.ranges:
            reach = 2 * self.d_max
            if f.positions.shape[1] == 3:
                entities.append(self.entity(ns, "ranges", spheres=self.balls(points, reach, s.RANGE)))
            else:
                size = Vector3(x=reach, y=reach, z=0.01)
                cylinders = [
                    CylinderPrimitive(pose=self.pose(*p), size=size, bottom_scale=1.0, top_scale=1.0, color=s.RANGE)
                    for p in points
                ]
                entities.append(self.entity(ns, "ranges", cylinders=cylinders))
        return SceneUpdate(entities=entities)

    def broken(self, ns, b):
        ends = self.xyz(b.positions[b.pairs.ravel()])
        names = ", ".join(f"{self.rids[i]}-{self.rids[j]}" for i, j in b.pairs[:20].tolist())
        meta = {"tick": b.tick, "links": names}
        line = self.lines(ends, [], 0.3, s.BROKEN)
        return SceneUpdate(entities=[self.entity(ns, f"broken/{b.tick}", self.highlight, meta, lines=[line])])

    def violation(self, ns, v):
        [point] = self.xyz(v.position[None])
        d = 4 * self.radius
        meta = {"tick": v.tick, "rid": v.rid, "length": f"{v.length:.6g}"}
        ring = self.balls([point], d, s.VIOLATOR)
        label = self.text([point[0], point[1], point[2] + d], f"{v.rid} over bound", 1.0)
        entity = self.entity(ns, f"violation/{v.rid}/{v.tick}", self.highlight, meta, spheres=ring, texts=[label])
        return SceneUpdate(entities=[entity])


def positions(n, dim, seed):
    """Random positions, some exactly 0 and some rounding to -0.0."""
    rng = np.random.default_rng(seed)
    p = rng.uniform(-40.0, 40.0, size=(n, dim))
    p[rng.random((n, dim)) < 0.2] = 0.0
    p[rng.random((n, dim)) < 0.1] = -1e-5
    return p


def pairs(n, links, seed):
    if not links or n < 2:
        return np.zeros((0, 2), dtype=np.int64)
    rng = np.random.default_rng(seed)
    a = rng.integers(0, n, size=3 * n)
    return np.stack([a, (a + rng.integers(1, n, size=len(a))) % n], axis=1)


CASES = [
    (n, dim, leader, links, ranges)
    for n, dim, leader, links, ranges in itertools.product((0, 1, 2, 50), (2, 3), (False, True), (False, True), (0, 1))
    if n or not leader
]


@pytest.mark.parametrize(("n", "dim", "leader", "links", "ranges"), CASES)
def test_a_frame_decodes_to_the_typed_message(n, dim, leader, links, ranges):
    seed = n * 100 + dim * 10 + leader * 4 + links * 2 + ranges
    p = positions(n, dim, seed)
    lead = int(np.random.default_rng(seed).integers(0, n)) if leader else -1
    frame = r.Frame(tick=17, positions=p, leader=lead, pairs=pairs(n, links, seed))
    fast = s.Scene(3.5, RIDS, bool(ranges), radius=0.4).frame(NS, frame)
    typed = Typed(3.5, RIDS, bool(ranges), radius=0.4).frame(NS, frame)
    assert isinstance(fast, bytes)
    assert decoded(fast) == decoded(typed.encode())


@pytest.mark.parametrize("dim", [2, 3])
def test_broken_links_and_violations_decode_to_the_typed_messages(dim):
    p = positions(50, dim, dim)
    fast, typed = s.Scene(3.5, RIDS, highlight=1.25), Typed(3.5, RIDS, highlight=1.25)
    broken = r.Broken(tick=9, positions=p, pairs=pairs(50, True, dim)[:25])
    assert decoded(fast.broken(NS, broken)) == decoded(typed.broken(NS, broken).encode())
    step = np.full(dim, 0.3)
    v = r.Offence(tick=9, robot=4, rid=RIDS[4], agent="a0", bound="strict", step=step, position=p[4])
    assert decoded(fast.violation(NS, v)) == decoded(typed.violation(NS, v).encode())
    assert fast.violation(NS, r.Offence(9, 4, RIDS[4], "a0", "strict", step)) is None


def test_every_coordinate_lands_in_place():
    """Not only equal to the reference: the values themselves, -0.0 read back as 0."""
    p = np.array([[1.23456, -2.5, 0.0], [-1e-5, 7.0, -3.0], [4.0, 0.0, 1e9]])
    got = decoded(s.Scene(3.5, RIDS).frame(NS, r.Frame(1, p, -1, np.array([[0, 2]]))))["entities"][0]
    spheres = [[b["pose"]["position"].get(k, 0.0) for k in "xyz"] for b in got["spheres"]]
    points = [[q.get(k, 0.0) for k in "xyz"] for q in got["lines"][0]["points"]]
    want = [[1.2346, -2.5, 0.0], [0.0, 7.0, -3.0], [4.0, 0.0, 1e9]]
    assert spheres == points == want and got["lines"][0]["indices"] == [0, 2]
    assert all(np.copysign(1.0, c) == 1.0 for c in np.ravel(points) if c == 0)
