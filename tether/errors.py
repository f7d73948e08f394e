"""One exception tree for the whole project: the CLI turns any TetherError into a clear message."""

from __future__ import annotations


class TetherError(Exception):
    """Base of every error tether raises on purpose."""


class ScenarioError(TetherError):
    """A scenario file or generator request is invalid; names the field and the problem."""

    def __init__(self, field: str, problem: str, source: str | None = None):
        self.field = field
        self.problem = problem
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}scenario field '{field}': {problem}")


class ParamsError(ScenarioError):
    """A steering or sensing parameter is out of range."""


class WireError(TetherError):
    """A bus message was rejected; `reason` is one of tether.wire.Rejection."""

    def __init__(self, reason: str, detail: str, key: str | None = None):
        self.reason = reason
        self.detail = detail
        self.key = key
        at = f" on {key}" if key else ""
        super().__init__(f"rejected ({reason}){at}: {detail}")


class ConfigError(TetherError):
    """A zenoh configuration or endpoint is unusable."""


class RunError(TetherError):
    """A distributed run could not start or finish (a process died, a start timed out)."""
