// Acceleration-limited step generation for one channel (mirror of wrist_driver/stepper.py).
//
// plan() runs every millisecond: first a moving target (SET_MOTION) advances by its velocity v_ff over 1 ms
// (a sub-step accumulator keeps it exact; it stops advancing MOTION_LEAD_MS plans after the command), then
// v_want = clip(v_ff + sign(d) min(v_max, floor(sqrt(2 a |d|))), -v_max, v_max) for the distance d to the
// target, and the speed (millisteps/s) moves toward it by at most a (steps/s^2) per millisecond. At the
// target, a speed within one step's stopping of v_ff becomes v_ff and the phase the target's: the motor
// then moves in step with the target (stops, for a fixed one).
// tick() runs at TICK_HZ from the timer interrupt: a phase accumulator adds the speed each tick and emits a
// step each time it passes TICK_HZ * 1000, i.e. at most one step per tick, spread evenly.
#pragma once
#include <stdint.h>

#include "atomic.h"
#include "config.h"

namespace wrist {

class Stepper {
 public:
  // Speed and acceleration limits; false (and unchanged) if out of range.
  bool set_limits(uint32_t max_speed, uint32_t acceleration);
  void plan();
  // One timer tick: +1 / -1 for a step in that direction, 0 for none.
  int8_t tick() {
    phase_ += velocity_msps_;
    if (phase_ >= PHASE_PER_STEP) {
      phase_ -= PHASE_PER_STEP;
      ++position_;
      return 1;
    }
    if (phase_ <= -PHASE_PER_STEP) {
      phase_ += PHASE_PER_STEP;
      --position_;
      return -1;
    }
    return 0;
  }
  void stop_here();

  // position_ changes in the step interrupt: read all four bytes at once.
  int32_t position() const {
    int32_t position;
    WRIST_ATOMIC_BEGIN
    position = position_;
    WRIST_ATOMIC_END
    return position;
  }
  int32_t target() const { return target_; }
  int32_t velocity_msps() const { return velocity_msps_; }
  // Truncated toward zero, as STATUS reports it.
  int32_t velocity() const { return velocity_msps_ / 1000; }
  int32_t feed_msps() const { return feed_msps_; }
  // A motor with a feedforward is moving even while its speed is momentarily zero (SET_POSITION: BUSY).
  bool moving() const { return velocity_msps_ != 0 || target_ != position() || feed_msps_ != 0; }
  // SET_TARGETS: a fixed target; any feedforward ends.
  void set_target(int32_t target) {
    target_ = target;
    feed_msps_ = 0;
    target_phase_ = 0;
    lead_ms_ = 0;
  }
  // SET_MOTION: the target now (steps), moving at feed_msps (millisteps/s) for MOTION_LEAD_MS plans.
  void set_motion(int32_t target, int32_t feed_msps) {
    target_ = target;
    feed_msps_ = feed_msps;
    target_phase_ = 0;
    lead_ms_ = feed_msps != 0 ? MOTION_LEAD_MS : 0;
  }
  // SET_MOTION_FINE: a moving target to 1/1000 step, t = 1000 n + f with 0 <= f < 1000 (floor division, also
  // for negative t): the target n steps with the sub-step phase f * 1000 (1e-6 step). With feed_msps 0 it is a
  // fixed target at the nearest step (halves up).
  void set_motion_fine(int32_t target_millisteps, int32_t feed_msps) {
    int32_t steps = target_millisteps / 1000;
    int32_t fraction = target_millisteps % 1000;  // C++ truncates toward zero: make it floor division
    if (fraction < 0) {
      fraction += 1000;
      --steps;
    }
    if (feed_msps == 0) {
      set_motion(fraction >= 500 ? steps + 1 : steps, 0);  // the nearest step, halves up
      return;
    }
    set_motion(steps, feed_msps);
    target_phase_ = fraction * (TARGET_PHASE_PER_STEP / 1000);
  }
  void set_position(int32_t position) {
    position_ = position;
    stop_here();
  }

  static const int32_t PHASE_PER_STEP = static_cast<int32_t>(TICK_HZ) * 1000;
  // The target's accumulator gains feed_msps once per 1 ms plan: 1e6 units per step.
  static const int32_t TARGET_PHASE_PER_STEP = 1000000;

 private:
  int32_t wanted_speed_msps() const;
  void advance_target();

  volatile int32_t position_ = 0;
  // Target state: only the main loop (handle, plan) touches it, never the step interrupt.
  int32_t target_ = 0;
  int32_t feed_msps_ = 0;
  int32_t target_phase_ = 0;
  uint16_t lead_ms_ = 0;
  volatile int32_t velocity_msps_ = 0;
  volatile int32_t phase_ = 0;
  uint32_t max_speed_ = 1000;
  uint32_t acceleration_ = 4000;
  // Precomputed so the 1 ms plan needs only 32-bit arithmetic on the AVR:
  uint32_t cruise_distance_ = 125;   // ceil(v_max^2 / 2a): from here on, cruise at v_max
  uint32_t stop_speed_msps_ = 89442;  // floor(sqrt(2a * 1e6)): a speed that stops within one step
};

uint32_t isqrt32(uint32_t value);
uint32_t isqrt64(uint64_t value);

}  // namespace wrist
