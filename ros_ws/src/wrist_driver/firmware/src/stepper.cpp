#include "stepper.h"

namespace wrist {

uint32_t isqrt32(uint32_t value) {
  uint32_t root = 0;
  uint32_t bit = 1UL << 30;
  while (bit > value) bit >>= 2;
  while (bit != 0) {
    if (value >= root + bit) {
      value -= root + bit;
      root = (root >> 1) + bit;
    } else {
      root >>= 1;
    }
    bit >>= 2;
  }
  return root;
}

uint32_t isqrt64(uint64_t value) {
  uint64_t root = 0;
  uint64_t bit = 1ULL << 62;
  while (bit > value) bit >>= 2;
  while (bit != 0) {
    if (value >= root + bit) {
      value -= root + bit;
      root = (root >> 1) + bit;
    } else {
      root >>= 1;
    }
    bit >>= 2;
  }
  return static_cast<uint32_t>(root);
}

bool Stepper::set_limits(uint32_t max_speed, uint32_t acceleration) {
  if (max_speed < 1 || max_speed > MAX_STEP_RATE || acceleration < 1 || acceleration > MAX_ACCELERATION) {
    return false;
  }
  max_speed_ = max_speed;
  acceleration_ = acceleration;
  uint32_t square = max_speed * max_speed;  // <= 1e8
  uint32_t twice_a = 2 * acceleration;
  cruise_distance_ = (square + twice_a - 1) / twice_a;
  stop_speed_msps_ = isqrt64(static_cast<uint64_t>(twice_a) * 1000000ULL);
  return true;
}

int32_t Stepper::wanted_speed_msps() const {
  int32_t distance = target_ - position_;
  int32_t limit = static_cast<int32_t>(max_speed_) * 1000;
  int32_t correction = 0;
  if (distance != 0) {
    uint32_t magnitude_distance =
        distance > 0 ? static_cast<uint32_t>(distance) : static_cast<uint32_t>(-distance);
    int32_t magnitude;
    // 2a|d| >= v_max^2 exactly when |d| >= ceil(v_max^2 / 2a).
    if (magnitude_distance >= cruise_distance_) {
      magnitude = limit;
    } else {
      magnitude = static_cast<int32_t>(isqrt32(2 * acceleration_ * magnitude_distance)) * 1000;
    }
    correction = distance > 0 ? magnitude : -magnitude;
  }
  int32_t wanted = feed_msps_ + correction;  // |each| <= 5e6: no overflow
  if (wanted > limit) wanted = limit;
  if (wanted < -limit) wanted = -limit;
  return wanted;
}

void Stepper::advance_target() {
  if (feed_msps_ == 0) return;
  target_phase_ += feed_msps_;
  while (target_phase_ >= TARGET_PHASE_PER_STEP) {
    target_phase_ -= TARGET_PHASE_PER_STEP;
    ++target_;
  }
  while (target_phase_ <= -TARGET_PHASE_PER_STEP) {
    target_phase_ += TARGET_PHASE_PER_STEP;
    --target_;
  }
  if (--lead_ms_ == 0) {  // the lead is used up: the target holds where it got to
    feed_msps_ = 0;
    target_phase_ = 0;
  }
}

void Stepper::plan() {
  advance_target();
  WRIST_ATOMIC_BEGIN
  int32_t speed = velocity_msps_;
  int32_t relative = speed - feed_msps_;
  uint32_t relative_magnitude =
      relative >= 0 ? static_cast<uint32_t>(relative) : static_cast<uint32_t>(-relative);
  if (target_ == position_ && relative_magnitude <= stop_speed_msps_) {
    // Within one step's stopping of the target's speed: move with the target (stop, for a fixed one).
    int32_t limit = static_cast<int32_t>(max_speed_) * 1000;
    int32_t follow = feed_msps_;
    if (follow > limit) follow = limit;
    if (follow < -limit) follow = -limit;
    velocity_msps_ = follow;
    phase_ = target_phase_ * static_cast<int32_t>(TICKS_PER_PLAN);
  } else {
    int32_t change = wanted_speed_msps() - speed;
    int32_t limit = static_cast<int32_t>(acceleration_);
    if (change > limit) change = limit;
    if (change < -limit) change = -limit;
    velocity_msps_ = speed + change;
  }
  WRIST_ATOMIC_END
}

void Stepper::stop_here() {
  WRIST_ATOMIC_BEGIN
  set_target(position_);
  velocity_msps_ = 0;
  phase_ = 0;
  WRIST_ATOMIC_END
}

}  // namespace wrist
