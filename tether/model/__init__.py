"""The world model as pure functions of explicit state (Gymnasium's functional style): `setup`
fixes a run's parameters, body frames and leader course; `initial` is its state at tick 0;
`observation` is every robot's reading of a state (the sensing of §II); `transition` applies
every robot's step. `course` is the leader's path, `sensing` the measurement model."""

from tether.model.world import Setup, WorldState, initial, observation, retarget, setup, transition

__all__ = ["Setup", "WorldState", "initial", "observation", "retarget", "setup", "transition"]
