"""`Readings`: the one batch shape of the core. B sensor readings of one dimension laid end to
end (ragged rows with offsets), as the world senses them, the wire carries them and the law
steers them. Reading b owns rows offsets[b]:offsets[b+1] of `ranges` r̂ (T,) and `bearings`
(T, dim − 1) (2D: θ; 3D: azimuth φ, zenith θ, radians), in its robot's body frame; the leader's
reading alone has a goal (`leaders[b]`, `goals[b]` a unit direction; other rows are zero).

Values are checked once, by `problems`, where readings enter the core: here on construction
(ValueError) and in the wire's decoder (a rejection per message)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

NON_FINITE = "holds NaN or inf"
NEGATIVE = "negative range"


def problems(offsets: np.ndarray, ranges: np.ndarray, bearings: np.ndarray, goals: np.ndarray) -> list[str | None]:
    """Per reading, what is wrong with its values (NON_FINITE before NEGATIVE), or None."""
    count = len(offsets) - 1
    with np.errstate(over="ignore", invalid="ignore"):
        total = float(ranges.sum()) + float(bearings.sum()) + float(goals.sum())
    if math.isfinite(total) and (not len(ranges) or float(ranges.min()) >= 0.0):
        return [None] * count  # (an overflowing sum of finite values takes the long way)
    owner = np.repeat(np.arange(count), np.diff(offsets))
    nonfinite = np.bincount(owner[~(np.isfinite(ranges) & np.isfinite(bearings).all(axis=1))], minlength=count) > 0
    nonfinite |= ~np.isfinite(goals).all(axis=1)
    negative = np.bincount(owner[ranges < 0], minlength=count) > 0
    return [
        NON_FINITE if bad else NEGATIVE if below else None for bad, below in zip(nonfinite.tolist(), negative.tolist())
    ]


_FIELDS = ("dim", "offsets", "ranges", "bearings", "goals", "leaders")


@dataclass(frozen=True, eq=False)
class Readings:
    dim: int
    offsets: np.ndarray
    ranges: np.ndarray
    bearings: np.ndarray
    goals: np.ndarray
    leaders: np.ndarray

    def __post_init__(self) -> None:
        if self.dim not in (2, 3):
            raise ValueError(f"readings are 2D or 3D, not {self.dim}D")
        offsets = np.asarray(self.offsets, dtype=np.int64).reshape(-1)
        ranges = np.asarray(self.ranges, dtype=float).reshape(-1)
        bearings = np.asarray(self.bearings, dtype=float)
        count = len(offsets) - 1
        if count < 0 or offsets[0] != 0 or offsets[-1] != len(ranges) or (np.diff(offsets) < 0).any():
            raise ValueError(f"offsets {offsets.tolist()[:8]} do not cover {len(ranges)} rows")
        if bearings.size != len(ranges) * (self.dim - 1):
            raise ValueError(f"{bearings.size} bearings for {len(ranges)} rows in {self.dim}D")
        goals = np.asarray(self.goals, dtype=float).reshape(count, self.dim)
        leaders = np.asarray(self.leaders, dtype=bool).reshape(count)
        put = object.__setattr__
        put(self, "offsets", offsets)
        put(self, "ranges", ranges)
        put(self, "bearings", bearings.reshape(len(ranges), self.dim - 1))
        put(self, "goals", goals)
        put(self, "leaders", leaders)
        found = problems(offsets, ranges, self.bearings, goals)
        bad = next((b for b, problem in enumerate(found) if problem), None)
        if bad is not None:
            raise ValueError(f"reading {bad} {found[bad]}")

    @classmethod
    def checked(cls, dim: int, offsets, ranges, bearings, goals, leaders) -> Readings:
        """Readings from arrays of readings already checked, in their exact shapes and types
        (offsets int64, ranges (T,), bearings (T, dim − 1), goals (B, dim) float64, leaders bool):
        a selection, an order or a concatenation of checked ones, or rows a decoder has just
        checked with `problems`. Nothing is checked again."""
        out = object.__new__(cls)
        put = object.__setattr__
        for name, value in zip(_FIELDS, (dim, offsets, ranges, bearings, goals, leaders)):
            put(out, name, value)
        return out

    @classmethod
    def one(cls, ranges, bearings, goal=None, dim: int | None = None) -> Readings:
        """A batch of one reading; `dim` is inferred from the bearings' columns if not given."""
        ranges = np.asarray(ranges, dtype=float).reshape(-1)
        bearings = np.asarray(bearings, dtype=float)
        if dim is None:
            dim = bearings.shape[1] + 1 if bearings.ndim == 2 else 2
        goals = np.zeros((1, dim)) if goal is None else np.asarray(goal, dtype=float).reshape(1, dim)
        return cls(dim, np.array([0, len(ranges)]), ranges, bearings, goals, np.array([goal is not None]))

    @classmethod
    def concat(cls, parts: list[Readings], dim: int) -> Readings:
        """The readings of `parts` (all of `dim`) in order, as one batch."""
        if not parts:
            return cls(
                dim,
                np.zeros(1, dtype=np.int64),
                np.zeros(0),
                np.zeros((0, dim - 1)),
                np.zeros((0, dim)),
                np.zeros(0, dtype=bool),
            )
        counts = np.concatenate([p.counts for p in parts])
        return cls.checked(
            dim,
            np.concatenate([[0], np.cumsum(counts)]),
            np.concatenate([p.ranges for p in parts]),
            np.concatenate([p.bearings for p in parts]),
            np.concatenate([p.goals for p in parts]),
            np.concatenate([p.leaders for p in parts]),
        )

    def __len__(self) -> int:
        return len(self.offsets) - 1

    @cached_property
    def counts(self) -> np.ndarray:
        """Rows of each reading (B,)."""
        return np.diff(self.offsets)

    @cached_property
    def starts(self) -> np.ndarray:
        """First row of each reading (B,)."""
        return self.offsets[:-1]

    @cached_property
    def owners(self) -> np.ndarray:
        """The reading of each row (T,)."""
        return np.repeat(np.arange(len(self)), self.counts)

    @cached_property
    def filled(self) -> np.ndarray:
        """Which readings have any row (B,)."""
        return self.counts > 0

    def select(self, keep: np.ndarray) -> Readings:
        """The readings where the boolean `keep` (B,) is set."""
        keep = np.asarray(keep, dtype=bool)
        counts = self.counts[keep]
        rows = np.repeat(keep, self.counts)
        return Readings.checked(
            self.dim,
            np.concatenate([[0], np.cumsum(counts)]),
            self.ranges[rows],
            self.bearings[rows],
            self.goals[keep],
            self.leaders[keep],
        )

    def take(self, order: np.ndarray) -> Readings:
        """The readings `order` (indices), in that order."""
        order = np.asarray(order, dtype=np.int64)
        counts = self.counts[order]
        rows = np.concatenate(
            [np.arange(lo, hi) for lo, hi in zip(self.starts[order], self.starts[order] + counts)]
            or [np.zeros(0, dtype=np.int64)]
        )
        return Readings.checked(
            self.dim,
            np.concatenate([[0], np.cumsum(counts)]),
            self.ranges[rows],
            self.bearings[rows],
            self.goals[order],
            self.leaders[order],
        )

    def reading(self, b: int) -> Readings:
        """Reading b alone, as a batch of one."""
        lo, hi = int(self.offsets[b]), int(self.offsets[b + 1])
        return Readings.checked(
            self.dim,
            np.array([0, hi - lo], dtype=np.int64),
            self.ranges[lo:hi],
            self.bearings[lo:hi],
            self.goals[b : b + 1],
            self.leaders[b : b + 1],
        )
