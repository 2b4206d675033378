#include "device.h"

#include <string.h>

#include "protocol.h"

namespace wrist {

namespace {

uint32_t read_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}

int32_t read_i32(const uint8_t* p) { return static_cast<int32_t>(read_u32(p)); }

uint8_t* write_u16(uint8_t* p, uint16_t value) {
  p[0] = static_cast<uint8_t>(value);
  p[1] = static_cast<uint8_t>(value >> 8);
  return p + 2;
}

uint8_t* write_u32(uint8_t* p, uint32_t value) {
  for (uint8_t i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(value >> (8 * i));
  return p + 4;
}

void ack(const Frame& request, Frame& reply) {
  reply.type = MSG_ACK;
  reply.seq = request.seq;
  reply.length = 0;
}

void nak(const Frame& request, NakReason reason, Frame& reply) {
  reply.type = MSG_NAK;
  reply.seq = request.seq;
  reply.length = 1;
  reply.body[0] = reason;
}

bool known_request(uint8_t type) { return type >= MSG_HEARTBEAT && type <= MSG_SET_MOTION_FINE; }

}  // namespace

uint32_t next_boot_id(uint32_t stored) { return stored >= 0xFFFFFFFEUL ? FIRST_BOOT_ID : stored + 1; }

Device::Device(uint32_t boot_ms, uint32_t boot_id) : boot_ms_(boot_ms), boot_id_(boot_id), last_valid_ms_(boot_ms) {}

void Device::handle(const Frame& request, uint32_t now_ms, Frame& reply) {
  last_valid_ms_ = now_ms;
  if (handshaken_ && request.type != MSG_HELLO && have_last_ && request.type == last_type_ &&
      request.seq == last_seq_) {
    reply = last_reply_;  // a retry of a request already executed: answer again, do not redo it
    return;
  }
  dispatch(request, now_ms, reply);
  have_last_ = true;
  last_type_ = request.type;
  last_seq_ = request.seq;
  last_reply_ = reply;
}

void Device::dispatch(const Frame& request, uint32_t now_ms, Frame& reply) {
  const uint8_t n = MOTOR_COUNT;
  const uint8_t* body = request.body;
  if (request.type == MSG_HELLO) {
    if (request.length != 1) return nak(request, NAK_BAD_LENGTH, reply);
    if (body[0] != PROTOCOL_VERSION) return nak(request, NAK_VERSION, reply);
    handshaken_ = true;
    disable();
    reply.type = MSG_HELLO_REPLY;
    reply.seq = request.seq;
    uint8_t* p = reply.body;
    *p++ = PROTOCOL_VERSION;
    *p++ = FIRMWARE_MAJOR;
    *p++ = FIRMWARE_MINOR;
    *p++ = FIRMWARE_PATCH;
    *p++ = MOTOR_COUNT;
    p = write_u16(p, MICROSTEPS_PER_REV);
    p = write_u16(p, WATCHDOG_MS);
    p = write_u16(p, MAX_STEP_RATE);
    p = write_u16(p, MOTION_LEAD_MS);
    p = write_u32(p, boot_id_);
    reply.length = static_cast<uint8_t>(p - reply.body);
    return;
  }
  if (!known_request(request.type)) return nak(request, NAK_UNKNOWN_TYPE, reply);
  if (!handshaken_) return nak(request, NAK_NOT_READY, reply);
  switch (request.type) {
    case MSG_HEARTBEAT:
      if (request.length != 0) return nak(request, NAK_BAD_LENGTH, reply);
      return ack(request, reply);
    case MSG_GET_STATUS:
      if (request.length != 0) return nak(request, NAK_BAD_LENGTH, reply);
      reply.seq = request.seq;
      return write_status(now_ms, reply);
    case MSG_SET_ENABLE:
      if (request.length != 1) return nak(request, NAK_BAD_LENGTH, reply);
      if (body[0] > 1) return nak(request, NAK_BAD_VALUE, reply);
      if (body[0]) {
        for (uint8_t i = 0; i < n; ++i) channels_[i].stop_here();
        enabled_ = true;
        watchdog_tripped_ = false;
      } else {
        disable();
      }
      return ack(request, reply);
    case MSG_SET_LIMITS: {
      if (request.length != 8 * n) return nak(request, NAK_BAD_LENGTH, reply);
      for (uint8_t i = 0; i < n; ++i) {
        uint32_t speed = read_u32(body + 8 * i);
        uint32_t acceleration = read_u32(body + 8 * i + 4);
        if (speed < 1 || speed > MAX_STEP_RATE || acceleration < 1 || acceleration > MAX_ACCELERATION) {
          return nak(request, NAK_BAD_VALUE, reply);
        }
      }
      for (uint8_t i = 0; i < n; ++i) channels_[i].set_limits(read_u32(body + 8 * i), read_u32(body + 8 * i + 4));
      return ack(request, reply);
    }
    case MSG_SET_TARGETS:
      if (request.length != 4 * n) return nak(request, NAK_BAD_LENGTH, reply);
      if (!enabled_) return nak(request, NAK_DISABLED, reply);
      for (uint8_t i = 0; i < n; ++i) channels_[i].set_target(read_i32(body + 4 * i));
      return ack(request, reply);
    case MSG_SET_MOTION: {
      if (request.length != 8 * n) return nak(request, NAK_BAD_LENGTH, reply);
      const int32_t max_feed = static_cast<int32_t>(MAX_STEP_RATE) * 1000;
      for (uint8_t i = 0; i < n; ++i) {
        int32_t target = read_i32(body + 8 * i);
        int32_t feed = read_i32(body + 8 * i + 4);
        // Compared without negating: -INT32_MIN would overflow.
        if (target > MAX_MOTION_TARGET || target < -MAX_MOTION_TARGET || feed > max_feed || feed < -max_feed) {
          return nak(request, NAK_BAD_VALUE, reply);
        }
      }
      if (!enabled_) return nak(request, NAK_DISABLED, reply);
      for (uint8_t i = 0; i < n; ++i) channels_[i].set_motion(read_i32(body + 8 * i), read_i32(body + 8 * i + 4));
      return ack(request, reply);
    }
    case MSG_SET_MOTION_FINE: {
      // Targets in millisteps: every int32 is a target within MAX_MOTION_TARGET steps; only the feed is checked.
      if (request.length != 8 * n) return nak(request, NAK_BAD_LENGTH, reply);
      const int32_t max_feed = static_cast<int32_t>(MAX_STEP_RATE) * 1000;
      for (uint8_t i = 0; i < n; ++i) {
        int32_t feed = read_i32(body + 8 * i + 4);
        if (feed > max_feed || feed < -max_feed) return nak(request, NAK_BAD_VALUE, reply);
      }
      if (!enabled_) return nak(request, NAK_DISABLED, reply);
      for (uint8_t i = 0; i < n; ++i) {
        channels_[i].set_motion_fine(read_i32(body + 8 * i), read_i32(body + 8 * i + 4));
      }
      return ack(request, reply);
    }
    default: {  // MSG_SET_POSITION
      if (request.length != 1 + 4 * n) return nak(request, NAK_BAD_LENGTH, reply);
      uint8_t mask = body[0];
      if (mask >> n) return nak(request, NAK_BAD_VALUE, reply);
      for (uint8_t i = 0; i < n; ++i) {
        if ((mask & (1u << i)) && channels_[i].moving()) return nak(request, NAK_BUSY, reply);
      }
      for (uint8_t i = 0; i < n; ++i) {
        if (mask & (1u << i)) channels_[i].set_position(read_i32(body + 1 + 4 * i));
      }
      return ack(request, reply);
    }
  }
}

void Device::disable() {
  enabled_ = false;
  for (uint8_t i = 0; i < MOTOR_COUNT; ++i) channels_[i].stop_here();
}

bool Device::check_watchdog(uint32_t now_ms) {
  if (enabled_ && now_ms - last_valid_ms_ > WATCHDOG_MS) {
    disable();
    watchdog_tripped_ = true;
    ++watchdog_trips_;
    return true;
  }
  return false;
}

void Device::plan() {
  if (!enabled_) return;
  for (uint8_t i = 0; i < MOTOR_COUNT; ++i) channels_[i].plan();
}

uint8_t Device::tick() {
  uint8_t steps = 0;
  if (!enabled_) return 0;
  for (uint8_t i = 0; i < MOTOR_COUNT; ++i) {
    int8_t step = channels_[i].tick();
    if (step > 0) steps |= static_cast<uint8_t>(1u << (2 * i));
    if (step < 0) steps |= static_cast<uint8_t>(3u << (2 * i));
  }
  return steps;
}

void Device::write_status(uint32_t now_ms, Frame& reply) const {
  uint8_t flags = 0;
  bool moving = false;
  for (uint8_t i = 0; i < MOTOR_COUNT; ++i) moving = moving || channels_[i].velocity_msps() != 0;
  if (enabled_) flags |= FLAG_ENABLED;
  if (watchdog_tripped_) flags |= FLAG_WATCHDOG_TRIPPED;
  if (moving) flags |= FLAG_MOVING;
  if (handshaken_) flags |= FLAG_HANDSHAKEN;
  reply.type = MSG_STATUS;
  uint8_t* p = write_u32(reply.body, now_ms - boot_ms_);
  *p++ = flags;
  p = write_u16(p, watchdog_trips_);
  p = write_u16(p, crc_errors_);
  for (uint8_t i = 0; i < MOTOR_COUNT; ++i) {
    p = write_u32(p, static_cast<uint32_t>(channels_[i].position()));
    p = write_u32(p, static_cast<uint32_t>(channels_[i].velocity()));
  }
  reply.length = static_cast<uint8_t>(p - reply.body);
}

}  // namespace wrist
