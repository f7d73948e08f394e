"""The wire contract of a run: key expressions, messages and codecs (see docs/protocol.md)."""

from tether.wire import keys
from tether.wire.codec import VERSION, Rejection
from tether.wire.messages import (
    AgentStats,
    GroupChange,
    GroupRequest,
    Recorded,
    RunInfo,
    State,
    Status,
    Target,
    TargetChange,
)
from tether.wire.rejections import Rejections
from tether.wire.robots import (
    Batch,
    CommandsIn,
    ReadingsIn,
    decode_batch,
    decode_commands,
    decode_readings,
    encode_batch,
    encode_command,
    encode_commands,
    encode_readings,
)

__all__ = [
    "VERSION",
    "AgentStats",
    "Batch",
    "CommandsIn",
    "GroupChange",
    "GroupRequest",
    "ReadingsIn",
    "Recorded",
    "Rejection",
    "Rejections",
    "RunInfo",
    "State",
    "Status",
    "Target",
    "TargetChange",
    "decode_batch",
    "decode_commands",
    "decode_readings",
    "encode_batch",
    "encode_command",
    "encode_commands",
    "encode_readings",
    "keys",
]
