"""The world model as pure functions of explicit state (Gymnasium's functional style): `setup`
fixes a run's parameters, body frames and leader course; `initial` is its state at tick 0;
`observation` is every robot's reading of a state (the sensing of §II); `transition` applies
every robot's step; `regroup` applies the joins and leaves of a tick (`group`, §VII).
`course` is the leader's path, `sensing` the measurement model."""

from tether.model.world import (
    Setup,
    WorldState,
    fit,
    initial,
    observation,
    present,
    regroup,
    retarget,
    setup,
    transition,
)

__all__ = [
    "Setup",
    "WorldState",
    "fit",
    "initial",
    "observation",
    "present",
    "regroup",
    "retarget",
    "setup",
    "transition",
]
