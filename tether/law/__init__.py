"""The Local Steering Strategy of the paper, as pure functions of readings (`tether.readings`):
`steer` decides every robot's step from its own reading alone, `admissible` audits a step against
the bound its reading allows. The compiled equations live by concern: `rows` (a reading's rows in
canonical order, eq. 2's directions, the one vector norm), `steps` (eq. 14, the leader's step, the
limit to a length), `bounds` (eq. 3 and the scalar bound of eq. 10), `safe` (the `safe` rule),
`rngbound` (mode `rng`), `decide` (the scalar modes in one pass), `corner` (eq. 9) and `costs`
(the exact minimisers of the costs of §III and §V)."""

from tether.law.batch import Decisions, admissible, steer

__all__ = ["Decisions", "admissible", "steer"]
