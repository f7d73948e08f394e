"""The Local Steering Strategy of the paper, as pure functions of readings (`tether.readings`):
`steer` decides every robot's step from its own reading alone, `admissible` audits a step against
the bound its reading allows. The equations live in `kernel` (eq. 3, 14, the `safe` rule),
`corner` (eq. 9) and `costs` (the exact minimisers of the costs of §III and §V)."""

from tether.law.batch import Decisions, admissible, steer

__all__ = ["Decisions", "admissible", "steer"]
