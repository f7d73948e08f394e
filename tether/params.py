"""Frozen parameters of the sensor model and of the local steering strategy (paper §II-§VI)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

from tether.errors import ParamsError

BOUND_MODES = ("strict", "corner", "corner-all", "safe", "rng")
CERTIFICATES = ("joint", "basic", "none")
STEP_RULES = ("cap", "safe", "eq3")
COSTS = ("gradient", "exact", "farthest")
BODY_FRAMES = ("random", "aligned")
NOISES = ("uniform", "extreme", "none")


@dataclass(frozen=True)
class Params:
    """Everything a robot knows about itself: sensor range and error bounds, and its steering law.

    Defaults are the paper's (§VI): d_max = 13, d0 = 8.5, Δr = 0.01·d_max, Δθ = 12°, γ = 0.07.
    """

    d_max: float = 13.0
    d0: float = 8.5
    range_error: float = 0.13
    angle_error_deg: float = 12.0
    gain: float = 0.07
    bound: str = "strict"
    cost: str = "gradient"
    v_max: float | None = None
    leader_speed: float = 0.3
    margin: float = 1e-9
    certificate: str = "joint"  # mode 'rng': how the leader proves a link redundant (docs/rng-bound.md)
    follower_certificate: str = "none"  # mode 'rng': the followers' ('none': they keep every link)
    step_rule: str = "cap"  # mode 'rng': the bound over the kept links

    def __post_init__(self) -> None:
        def need(ok: bool, name: str, problem: str) -> None:
            if not ok:
                raise ParamsError(name, problem)

        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ParamsError(f.name, f"must be finite, got {value}")
        need(self.d_max > 0, "d_max", f"must be > 0, got {self.d_max}")
        need(0 <= self.range_error < self.d_max, "range_error", "must be in [0, d_max)")
        need(0 < self.d0 <= self.d_m, "d0", f"must be in (0, d_m = {self.d_m:g}], got {self.d0}")
        need(0 <= self.angle_error_deg < 90, "angle_error_deg", "must be in [0, 90) degrees")
        need(self.gain > 0, "gain", f"must be > 0, got {self.gain}")
        need(self.bound in BOUND_MODES, "bound", f"must be one of {', '.join(BOUND_MODES)}, got {self.bound!r}")
        need(self.cost in COSTS, "cost", f"must be one of {', '.join(COSTS)}, got {self.cost!r}")
        need(self.v_max is None or self.v_max > 0, "v_max", "must be > 0 or absent")
        need(self.leader_speed >= 0, "leader_speed", "must be >= 0")
        need(0 <= self.margin < 1e-3, "margin", "must be in [0, 1e-3)")
        for name in ("certificate", "follower_certificate"):
            value = getattr(self, name)
            need(value in CERTIFICATES, name, f"must be one of {', '.join(CERTIFICATES)}, got {value!r}")
        need(
            self.step_rule in STEP_RULES, "step_rule", f"must be one of {', '.join(STEP_RULES)}, got {self.step_rule!r}"
        )

    @property
    def d_m(self) -> float:
        """d_m = d_max − Δr (eq. 1)."""
        return self.d_max - self.range_error

    @property
    def angle_error(self) -> float:
        """Δθ in radians."""
        return math.radians(self.angle_error_deg)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> Params:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ParamsError(unknown[0], "unknown parameter")
        return cls(**data)
