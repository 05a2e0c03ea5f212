// The fault injector of the robot stand-in (params/faults.h): decides each datagram's fate on the link —
// lost (at random or in a burst), duplicated, one byte corrupted, delayed, held back behind the next — and
// alters the sensor values the robot sends. Deterministic for a given seed and sequence of calls.
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include "scara/params/faults.h"

namespace scara {

class LinkFaults {
 public:
  enum class Direction { kToRobot, kToController };

  struct Fate {
    bool lost = false;
    int copies = 1;        // 2: duplicated
    bool corrupt = false;  // flip `corrupt_mask` in byte `corrupt_at`
    std::size_t corrupt_at = 0;
    std::uint8_t corrupt_mask = 0;
    double delay = 0;  // s of transit beyond the loopback's own
  };

  struct Counts {
    long datagrams = 0, lost = 0, lost_in_bursts = 0, duplicated = 0, corrupted = 0, delayed = 0,
         reordered = 0;
  };

  LinkFaults(const FaultParams& faults, double sample_period);

  // The fate of a datagram of `size` bytes travelling in `direction` at robot time t (s).
  Fate Decide(Direction direction, double t, std::size_t size);
  // The sensor faults active at robot time t applied to what the robot is about to send (rad).
  void ApplySensors(double t, std::array<double, 2>& q, std::array<double, 2>& tilt_E);

  bool any() const { return any_; }
  const Counts& counts(Direction d) const { return counts_[static_cast<int>(d)]; }
  long faulted_sensor_samples() const { return faulted_sensor_samples_; }

 private:
  FaultParams faults_;
  double sample_period_;
  bool any_ = false;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::array<Counts, 2> counts_{};
  std::array<double, 4> last_clean_{};  // each channel's last value before a fault (for "stuck")
  std::array<double, 4> held_{};
  std::array<bool, 4> was_stuck_{};
  long faulted_sensor_samples_ = 0;
};

}  // namespace scara
