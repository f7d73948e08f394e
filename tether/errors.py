"""One exception tree for the whole project: the CLI turns any TetherError into a clear message."""

from __future__ import annotations

import re

SHOWN = 60  # characters of an input an error message shows at most
LINE = 240  # characters of one line of an error message at most
SOURCE = 80  # characters of the file an error names (its path) at most
RUST_AT = re.compile(r"\s+at\s+\S+\.rs:\d+\b\.?")  # where in zenoh's Rust source an error arose: no help to a user


def shown(text: str, limit: int = SHOWN) -> str:
    """`text` as an error message names it: on one line, and of a long one its head and tail
    with the count of what was left out, so a message stays short whatever the input's size."""
    one = re.sub(r"\s+", " ", str(text))
    if len(one) <= limit:
        return one
    keep = max(limit - 20, 8)
    return f"{one[: keep // 2 + keep % 2]}...({len(one) - keep} more)...{one[len(one) - keep // 2 :]}"


def brief(message: str, lines: bool = False) -> str:
    """An error message as the command line prints it, without the Rust source locations of
    zenoh's errors: one line of at most LINE characters (with
    `lines`, each of its lines so: a failed child's message quotes the end of its log)."""
    message = RUST_AT.sub("", str(message))
    if lines:
        return "\n".join(shown(line, LINE) if len(line) > LINE else line for line in message.splitlines())
    return shown(message, LINE)


class TetherError(Exception):
    """Base of every error tether raises on purpose."""


class ScenarioError(TetherError):
    """A scenario file or generator request is invalid; names the field and the problem."""

    def __init__(self, field: str, problem: str, source: str | None = None):
        self.field = field
        self.problem = problem
        self.source = source
        where = f"{shown(source, SOURCE)}: " if source else ""
        super().__init__(f"{where}scenario field '{field}': {problem}")


class ParamsError(ScenarioError):
    """A steering or sensing parameter is out of range."""


class LawError(ScenarioError):
    """A steering law cannot be loaded, or its own parameters are invalid; names the field
    (law.name, law.params.NAME)."""


class Nonconforming(TetherError):
    """A law fails properties of `tether check-law` (tether.conformance.law_properties)."""


class OptionError(TetherError):
    """A command-line option is out of range or names an unusable file; names the option."""

    def __init__(self, option: str, problem: str):
        self.option, self.problem = option, problem
        super().__init__(f"option {option}: {problem}")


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


class Incomplete(RunError):
    """A run or log that ended before it was whole: aborted, recorded from a late tick, or cut
    short. Carries what was measured anyway (`result`)."""

    code = 3

    def __init__(self, message: str, result: dict | None = None):
        self.result = result or {}
        super().__init__(message)


class Interrupted(RunError):
    """The run was stopped by a signal (SIGTERM, SIGINT, SIGHUP)."""

    def __init__(self, signum: int):
        import signal

        self.signum = signum
        self.code = 128 + signum
        super().__init__(f"interrupted by {signal.Signals(signum).name}")
