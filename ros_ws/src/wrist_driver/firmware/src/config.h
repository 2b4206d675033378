// Compile-time constants of the wrist firmware. The host driver learns them from the HELLO handshake
// (PROTOCOL.md); wrist_driver/device_model.py's DeviceConfig holds the same defaults for the emulator.
#pragma once
#include <stdint.h>

namespace wrist {

// 4: SET_MOTION_FINE (moving targets to 1/1000 step). 3: boot_id in HELLO_REPLY. 2: SET_MOTION (targets with
// a velocity) and motion_lead_ms in HELLO_REPLY.
const uint8_t PROTOCOL_VERSION = 4;
const uint8_t FIRMWARE_MAJOR = 1;
const uint8_t FIRMWARE_MINOR = 4;  // 1.4.0: SET_MOTION_FINE; 1.3.0: 3200 microsteps/rev (was 1600 in 1.2.0)
const uint8_t FIRMWARE_PATCH = 0;

const uint8_t MOTOR_COUNT = 4;
// 200 full steps (1.8 deg) x 16 microsteps: the DM542 DIP switches must be set to 3200 pulses/rev. 16, not
// 8: quantisation at 1600/rev excited the wrist's ~7 Hz mode (wrist_model's wrist.yaml has the figures); the
// host's mapping comes from that description and must match (the driver checks it against HELLO_REPLY).
const uint16_t MICROSTEPS_PER_REV = 3200;
// Motors are disabled when no valid frame arrived for longer than this (the issue asks for <= 250 ms).
const uint16_t WATCHDOG_MS = 200;
// One step pulse needs a high and a low timer tick: at most half the tick rate. At 10 kHz the step
// interrupt (measured in simavr: mean 638, worst 810 cycles with four motors at full speed) fits the 1600
// cycles between ticks at 16 MHz with room for loop(); at 20 kHz (800 cycles) it would not.
const uint32_t TICK_HZ = 10000;
const uint16_t MAX_STEP_RATE = 5000;
const uint32_t MAX_ACCELERATION = 1000000;
const uint16_t TICKS_PER_PLAN = TICK_HZ / 1000;
// A SET_MOTION target moves along its velocity for this many 1 ms plans, then holds: five 10 ms command
// periods, so a command or two may be late or lost without a stop, and a silent host leaves the motor at
// most MOTION_LEAD_MS x velocity past its last command (the watchdog then disables it).
const uint16_t MOTION_LEAD_MS = 50;
// Largest |target| of a SET_MOTION (steps): the advance can then never overflow an int32.
const int32_t MAX_MOTION_TARGET = 1L << 30;

// Frames: payload = type seq body crc16; one frame fits the Mega's 64-byte serial receive buffer.
const uint8_t MAX_PAYLOAD = 60;
const uint8_t MAX_BODY = MAX_PAYLOAD - 4;
const uint8_t MAX_ENCODED = MAX_PAYLOAD + 2;

const uint32_t BAUD_RATE = 115200;

// The boot id of a board whose EEPROM boot counter was never written (erased: 0xFFFFFFFF).
const uint32_t FIRST_BOOT_ID = 1;

}  // namespace wrist
