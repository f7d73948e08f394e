"""The wire contract of a run: key expressions, messages and codecs (see docs/protocol.md)."""

from tether.wire import keys
from tether.wire.codec import VERSION, Rejection
from tether.wire.rejections import Rejections
from tether.wire.messages import AgentStats, Command, Reading, RunInfo, State, Status

__all__ = ["keys", "VERSION", "Rejection", "Rejections", "AgentStats", "Command", "Reading", "RunInfo", "State", "Status"]
