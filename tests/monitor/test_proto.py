"""The hand-written protobuf encoding: varints on both sides of the small-value table."""

from monitor import proto


def decoded(data: bytes) -> int:
    value = 0
    for shift, byte in enumerate(data):
        value |= (byte & 0x7F) << (7 * shift)
        assert (byte & 0x80) == (0 if shift == len(data) - 1 else 0x80)
    return value


def test_varints_round_trip_across_the_table():
    for value in (0, 1, 127, 128, 300, 16383, 16384, 2**21 - 1, 2**21, 2**63 - 1):
        assert decoded(proto.varint(value)) == value
        assert proto.varint(value) == proto._varint(value)
