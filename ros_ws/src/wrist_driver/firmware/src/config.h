// Compile-time constants of the wrist firmware. The host driver learns them from the HELLO handshake
// (PROTOCOL.md); wrist_driver/device_model.py's DeviceConfig holds the same defaults for the emulator.
#pragma once
#include <stdint.h>

namespace wrist {

// 4: SET_MOTION_FINE (moving targets to 1/1000 step). 3: boot_id in HELLO_REPLY. 2: SET_MOTION (targets with
// a velocity) and motion_lead_ms in HELLO_REPLY.
const uint8_t PROTOCOL_VERSION = 4;
const uint8_t FIRMWARE_MAJOR = 1;
// 1.5.0: 6400 microsteps/rev and 10000 steps/s; 1.4.0: SET_MOTION_FINE; 1.3.0: 3200 microsteps/rev (was 1600)
const uint8_t FIRMWARE_MINOR = 5;
const uint8_t FIRMWARE_PATCH = 0;

const uint8_t MOTOR_COUNT = 4;
// 200 full steps (1.8 deg) x 32 microsteps: the DM542 DIP switches must be set to 6400 pulses/rev. 32, not
// 16 (or 8 before): every microstep rings the wrist's ~6 Hz tendon mode (wrist_model's wrist.yaml has the
// figures); the host's mapping comes from that description and must match (the driver checks it against
// HELLO_REPLY).
const uint16_t MICROSTEPS_PER_REV = 6400;
// Motors are disabled when no valid frame arrived for longer than this (the issue asks for <= 250 ms).
const uint16_t WATCHDOG_MS = 200;
// The interrupt pulses STEP within its tick (3 us high, the rest of the tick low): at most one step per tick.
// At 10 kHz it (measured in simavr with four motors at full speed, firmware/README.md) fits the 1600 cycles
// between ticks at 16 MHz with room for loop(); at 20 kHz (800 cycles) it would not. 1.4.0 and before held
// a pulse high for a whole tick, so a motor stepped at most every other tick (5000 steps/s).
const uint32_t TICK_HZ = 10000;
const uint16_t MAX_STEP_RATE = TICK_HZ;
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
