"""The recorder reads the stamp a serialized message opens with, without decoding it."""

import pytest
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from wrist_bringup.mcap_record import cdr_leading_stamp
from wrist_interfaces.msg import StateEstimate


@pytest.mark.parametrize("message_type", [JointState, StateEstimate])
def test_a_headers_stamp_is_read_from_the_bytes(message_type):
    message = message_type()
    message.header.stamp.sec, message.header.stamp.nanosec = 12, 345_678_901
    message.header.frame_id = "wrist_base"
    assert cdr_leading_stamp(serialize_message(message)) == 12_345_678_901


def test_a_clocks_time_is_read_from_the_bytes():
    message = Clock()
    message.clock.sec, message.clock.nanosec = 68, 500_000_000
    assert cdr_leading_stamp(serialize_message(message)) == 68_500_000_000


def test_big_endian_cdr_is_read_too():
    data = bytes([0, 0, 0, 0]) + (7).to_bytes(4, "big") + (9).to_bytes(4, "big")
    assert cdr_leading_stamp(data) == 7_000_000_009


@pytest.mark.parametrize("data", [b"", b"\x00\x01\x00\x00\x01", b"\x07\x07\x00\x00" + bytes(8)])
def test_bytes_that_are_not_such_a_message_are_named(data):
    with pytest.raises(ValueError, match="not a CDR message"):
        cdr_leading_stamp(data)
