// Message types, NAK reasons and status flags of the wrist serial protocol (PROTOCOL.md).
#pragma once
#include <stdint.h>

namespace wrist {

enum MsgType : uint8_t {
  MSG_HELLO = 0x01,
  MSG_HEARTBEAT = 0x02,
  MSG_GET_STATUS = 0x03,
  MSG_SET_ENABLE = 0x04,
  MSG_SET_LIMITS = 0x05,
  MSG_SET_TARGETS = 0x06,
  MSG_SET_POSITION = 0x07,
  MSG_SET_MOTION = 0x08,
  MSG_SET_MOTION_FINE = 0x09,
  MSG_ACK = 0x80,
  MSG_NAK = 0x81,
  MSG_HELLO_REPLY = 0x82,
  MSG_STATUS = 0x83,
};

enum NakReason : uint8_t {
  NAK_BAD_LENGTH = 1,
  NAK_UNKNOWN_TYPE = 2,
  NAK_NOT_READY = 3,
  NAK_BAD_VALUE = 4,
  NAK_DISABLED = 5,
  NAK_VERSION = 6,
  NAK_BUSY = 7,
};

enum StatusFlag : uint8_t {
  FLAG_ENABLED = 0x01,
  FLAG_WATCHDOG_TRIPPED = 0x02,
  FLAG_MOVING = 0x04,
  FLAG_HANDSHAKEN = 0x08,
};

}  // namespace wrist
