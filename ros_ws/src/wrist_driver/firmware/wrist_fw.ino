// Arduino Mega 2560 firmware of the wrist's four tendon steppers (DM542 step/dir/enable inputs).
//
// The protocol logic, watchdog and step planning live in src/ (portable C++, also built for the host and
// tested there against the Python driver with shared vectors). This file is only the AVR I/O:
//   Timer1 interrupt at TICK_HZ (10 kHz): asks the channels for this tick's steps, sets DIR (held >= 5 us
//     before the step edge, as the DM542 wants) and pulses STEP for 3 us (the DM542 wants >= 2.5 us).
//   loop(): serial bytes -> frames -> replies; one speed plan per elapsed millisecond; the protocol
//     watchdog (motors off WATCHDOG_MS after the last valid frame); the enable outputs; the AVR watchdog.
// Pins (one port each, so a whole tick is a single register write):
//   STEP  motor 1..4: D22 D24 D26 D28 = PA0 PA2 PA4 PA6
//   DIR   motor 1..4: D23 D25 D27 D29 = PA1 PA3 PA5 PA7   (high = negative step direction)
//   ENA   motor 1..4: D30 D31 D32 D33 = PC7 PC6 PC5 PC4   (high = driver enabled; see README.md wiring)
// Boot id: a 32-bit boot counter at EEPROM address 0, counted on at every boot (reset, watchdog reset, power
// up) and reported in HELLO_REPLY, so the host can tell a reconnect to the same boot (step counts valid) from
// a reboot (counts lost, shafts may have moved). One EEPROM write per boot: the 100 000-cycle endurance of a
// cell lasts 100 000 boots (a boot per port open, as the Mega resets on DTR).
#include <avr/eeprom.h>
#include <avr/wdt.h>
#include <util/delay.h>

#include "src/config.h"
#include "src/device.h"
#include "src/frame.h"

using wrist::Device;
using wrist::Frame;
using wrist::FrameParser;

static Device device(0);
static FrameParser parser;
static volatile uint8_t plans_due = 0;
static volatile uint8_t ticks_in_plan = 0;

static const uint8_t STEP_BITS = 0x55;
static const uint8_t DIR_BITS = 0xAA;
static const uint8_t ENABLE_BITS = 0xF0;
static uint32_t* const BOOT_COUNTER = reinterpret_cast<uint32_t*>(0);  // EEPROM address 0..3

ISR(TIMER1_COMPA_vect) {
  uint8_t steps = device.tick();
  if (steps) {
    uint8_t stepping = steps & STEP_BITS;
    uint8_t dir_mask = static_cast<uint8_t>(stepping << 1);
    uint8_t port = PORTA;
    uint8_t wanted = static_cast<uint8_t>((port & ~dir_mask) | (steps & dir_mask));
    if (wanted != port) {
      PORTA = wanted;
      _delay_us(6);  // DM542 direction set-up time before the step edge: >= 5 us, with a margin
    }
    // The whole pulse within this tick (the DM542 wants >= 2.5 us high and low): STEP is low for the rest
    // of the 100 us tick, so a motor may step every tick (MAX_STEP_RATE = TICK_HZ).
    PORTA = static_cast<uint8_t>(wanted | stepping);
    _delay_us(3);
    PORTA = wanted;
  }
  if (++ticks_in_plan >= wrist::TICKS_PER_PLAN) {
    ticks_in_plan = 0;
    if (plans_due < 255) ++plans_due;
  }
}

static void send(const Frame& reply) {
  uint8_t wire[wrist::MAX_ENCODED];
  size_t length = wrist::encode_frame(reply, wire);
  Serial.write(wire, length);
}

void setup() {
  DDRA = 0xFF;
  PORTA = 0;
  DDRC |= ENABLE_BITS;
  PORTC &= static_cast<uint8_t>(~ENABLE_BITS);
  Serial.begin(wrist::BAUD_RATE);
  noInterrupts();
  TCCR1A = 0;
  TCCR1B = _BV(WGM12) | _BV(CS10);  // CTC, no prescaler
  OCR1A = static_cast<uint16_t>(F_CPU / wrist::TICK_HZ - 1);
  TIMSK1 |= _BV(OCIE1A);
  interrupts();
  wdt_enable(WDTO_120MS);  // a hung loop resets the MCU; its pins float and the fail-safe wiring disables
  // Before the first request is read: at most 4 EEPROM byte writes of 3.4 ms, well inside the AVR watchdog.
  uint32_t boot_id = wrist::next_boot_id(eeprom_read_dword(BOOT_COUNTER));
  eeprom_update_dword(BOOT_COUNTER, boot_id);
  wdt_reset();
  device.set_boot_id(boot_id);
}

void loop() {
  wdt_reset();
  while (Serial.available() > 0) {
    uint16_t rejected_before = parser.rejected();
    Frame request;
    if (parser.feed(static_cast<uint8_t>(Serial.read()), request)) {
      Frame reply;
      device.handle(request, millis(), reply);
      send(reply);
    }
    device.note_rejected_frames(static_cast<uint16_t>(parser.rejected() - rejected_before));
  }
  uint8_t due;
  noInterrupts();
  due = plans_due;
  plans_due = 0;
  interrupts();
  // One plan even if the loop fell behind: the speed then changes by at most one acceleration step.
  if (due) device.plan();
  device.check_watchdog(millis());
  if (device.enabled()) {
    PORTC |= ENABLE_BITS;
  } else {
    PORTC &= static_cast<uint8_t>(~ENABLE_BITS);
  }
}
