// The firmware's protocol logic, without I/O: mirror of wrist_driver/device_model.py, rule for rule.
//
// handle() answers each CRC-valid request with exactly one reply carrying its seq (ACK, NAK, HELLO_REPLY or
// STATUS) and caches it, so a retransmission (same type and seq) is answered again without running twice.
// check_watchdog() disables the motors once no valid frame came for WATCHDOG_MS. Times are milliseconds.
// The boot id (HELLO_REPLY) tells the host which boot of the firmware it talks to: the step counters are
// continuous within one boot only.
#pragma once
#include <stdint.h>

#include "config.h"
#include "frame.h"
#include "stepper.h"

namespace wrist {

// The boot id after `stored` (the EEPROM boot counter; 0xFFFFFFFF = erased): 1, 2, ... 0xFFFFFFFE, then 1
// again, never 0 nor the erased value. Mirror of device_model.next_boot_id.
uint32_t next_boot_id(uint32_t stored);

class Device {
 public:
  explicit Device(uint32_t boot_ms = 0, uint32_t boot_id = FIRST_BOOT_ID);
  // Once at boot, before the first request (the Mega reads its boot counter from EEPROM in setup()).
  void set_boot_id(uint32_t boot_id) { boot_id_ = boot_id; }
  // Answers one CRC-valid request frame (reply written to `reply`).
  void handle(const Frame& request, uint32_t now_ms, Frame& reply);
  // True on a new trip: motors disabled because the host went quiet.
  bool check_watchdog(uint32_t now_ms);
  // One millisecond of speed planning on every channel (the steps come from the timer ticks).
  void plan();
  // One timer tick on every channel; bit 2i set = motor i stepped, bit 2i+1 = in the negative direction.
  uint8_t tick();
  void note_rejected_frames(uint16_t count) { crc_errors_ = static_cast<uint16_t>(crc_errors_ + count); }

  bool enabled() const { return enabled_; }
  const Stepper& channel(uint8_t i) const { return channels_[i]; }

 private:
  void dispatch(const Frame& request, uint32_t now_ms, Frame& reply);
  void disable();
  void write_status(uint32_t now_ms, Frame& reply) const;

  Stepper channels_[MOTOR_COUNT];
  uint32_t boot_ms_;
  uint32_t boot_id_;
  uint32_t last_valid_ms_;
  bool handshaken_ = false;
  bool enabled_ = false;
  bool watchdog_tripped_ = false;
  uint16_t watchdog_trips_ = 0;
  uint16_t crc_errors_ = 0;
  bool have_last_ = false;
  uint8_t last_type_ = 0;
  uint8_t last_seq_ = 0;
  Frame last_reply_;
};

}  // namespace wrist
