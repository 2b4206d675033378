"""Message bodies: encode/decode round trips and size checks."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from wrist_driver.framing import MAX_BODY
from wrist_driver.messages import (
    PROTOCOL_VERSION,
    BodyError,
    HelloReply,
    Status,
    StatusFlag,
    decode_limits,
    decode_motion,
    decode_motion_fine,
    decode_set_position,
    decode_targets,
    encode_limits,
    encode_motion,
    encode_motion_fine,
    encode_set_position,
    encode_targets,
)

int32 = st.integers(-(2**31), 2**31 - 1)
uint32 = st.integers(0, 2**32 - 1)


@given(st.lists(int32, min_size=4, max_size=4))
def test_targets_round_trip(targets):
    assert decode_targets(encode_targets(targets)) == targets


@given(st.lists(st.tuples(uint32, uint32), min_size=4, max_size=4))
def test_limits_round_trip(pairs):
    speeds, accelerations = [p[0] for p in pairs], [p[1] for p in pairs]
    assert decode_limits(encode_limits(speeds, accelerations)) == (speeds, accelerations)


@given(st.integers(0, 255), st.lists(int32, min_size=4, max_size=4))
def test_set_position_round_trip(mask, positions):
    assert decode_set_position(encode_set_position(mask, positions)) == (mask, positions)


@given(
    st.integers(0, 2**32 - 1),
    st.integers(0, 15),
    st.integers(0, 65535),
    st.integers(0, 65535),
    st.lists(st.tuples(int32, int32), min_size=4, max_size=4),
)
def test_status_round_trip_and_fits_one_frame(uptime, flags, trips, crc_errors, motors):
    status = Status(
        uptime, StatusFlag(flags), trips, crc_errors, tuple(m[0] for m in motors), tuple(m[1] for m in motors)
    )
    body = status.encode()
    assert len(body) <= MAX_BODY
    assert Status.decode(body) == status


@given(uint32)
def test_hello_reply_round_trip(boot_id):
    hello = HelloReply(3, (1, 2, 3), 4, 1600, 200, 10000, 50, boot_id)
    body = hello.encode()
    assert len(body) == 17
    assert body[-4:] == boot_id.to_bytes(4, "little")
    assert HelloReply.decode(body) == hello


@pytest.mark.parametrize(("version", "size"), [(1, 11), (2, 13)])
def test_an_older_hello_reply_is_refused_naming_sizes_and_version(version, size):
    older = HelloReply(version, (1, 0, 0), 4, 1600, 200, 5000).encode()[:size]  # no boot id (nor lead)
    with pytest.raises(
        BodyError,
        match=rf"must be 17 bytes \(protocol {PROTOCOL_VERSION}\), got {size} \(protocol version {version}\)",
    ):
        HelloReply.decode(older)


@given(st.lists(st.tuples(int32, int32), min_size=4, max_size=4))
def test_motion_round_trip_and_fits_one_frame(pairs):
    targets, velocities = [p[0] for p in pairs], [p[1] for p in pairs]
    body = encode_motion(targets, velocities)
    assert len(body) == 32 and len(body) <= MAX_BODY
    assert decode_motion(body) == (targets, velocities)


def test_motion_decode_names_the_expected_size():
    with pytest.raises(BodyError, match="SET_MOTION body must be 8 n bytes, got 12"):
        decode_motion(b"\x00" * 12)


def test_status_decode_names_the_expected_size():
    with pytest.raises(BodyError, match="STATUS body must be"):
        Status.decode(b"\x00" * 12)


@given(st.lists(int32, min_size=4, max_size=4), st.lists(int32, min_size=4, max_size=4))
def test_fine_motion_round_trip(targets, velocities):
    body = encode_motion_fine(targets, velocities)
    assert len(body) == 32
    assert decode_motion_fine(body) == (targets, velocities)


def test_a_fine_motion_body_of_the_wrong_size_is_refused_naming_it():
    with pytest.raises(BodyError, match="SET_MOTION_FINE body must be 8 n bytes, got 12"):
        decode_motion_fine(bytes(12))
