"""Benchmarks: tether against the bus's own ceiling and the in-process floor (`make bench`)."""


def scenario_args(robots: int) -> list[str]:
    """The benched scenario of a swarm size, as `tether` arguments: `paper` at 32, else `large`."""
    return ["paper"] if robots == 32 else ["large", "--robots", str(robots)]
