#include "scara/hw/link_faults.h"

#include <cmath>

namespace scara {

LinkFaults::LinkFaults(const FaultParams& faults, double sample_period)
    : faults_(faults), sample_period_(sample_period), rng_(faults.seed) {
  auto active = [](const LinkDirectionFaults& d) {
    return d.loss > 0 || d.duplicate > 0 || d.corrupt > 0 || d.delay > 0 || d.jitter > 0 || d.reorder > 0;
  };
  any_ = active(faults.to_robot) || active(faults.to_controller) || !faults.bursts.empty() ||
         !faults.sensors.empty();
}

LinkFaults::Fate LinkFaults::Decide(Direction direction, double t, std::size_t size) {
  const bool to_robot = direction == Direction::kToRobot;
  const LinkDirectionFaults& f = to_robot ? faults_.to_robot : faults_.to_controller;
  Counts& c = counts_[static_cast<int>(direction)];
  ++c.datagrams;
  Fate fate;
  for (const LossBurst& b : faults_.bursts) {
    // A burst covers `samples` whole sample periods from its start.
    if ((to_robot ? b.to_robot : b.to_controller) && t >= b.at - 1e-9 &&
        t < b.at + b.samples * sample_period_ - 1e-9) {
      fate.lost = true;
      ++c.lost_in_bursts;
      return fate;
    }
  }
  // One draw per fault kind, always in this order, so that a fault's sequence does not depend on the others.
  const double u_loss = uniform_(rng_), u_dup = uniform_(rng_), u_corrupt = uniform_(rng_),
               u_jitter = uniform_(rng_), u_reorder = uniform_(rng_), u_byte = uniform_(rng_),
               u_bit = uniform_(rng_);
  if (u_loss < f.loss) {
    fate.lost = true;
    ++c.lost;
    return fate;
  }
  if (u_dup < f.duplicate) {
    fate.copies = 2;
    ++c.duplicated;
  }
  if (u_corrupt < f.corrupt && size > 0) {
    fate.corrupt = true;
    fate.corrupt_at = std::min(size - 1, static_cast<std::size_t>(u_byte * static_cast<double>(size)));
    fate.corrupt_mask = static_cast<std::uint8_t>(1u << std::min(7, static_cast<int>(u_bit * 8)));
    ++c.corrupted;
  }
  fate.delay = f.delay + f.jitter * u_jitter;
  if (u_reorder < f.reorder) {
    fate.delay += sample_period_;
    ++c.reordered;
  }
  c.delayed += fate.delay > 0;
  return fate;
}

void LinkFaults::ApplySensors(double t, std::array<double, 2>& q, std::array<double, 2>& tilt_E) {
  double* value[4] = {&q[0], &q[1], &tilt_E[0], &tilt_E[1]};
  bool faulted = false;
  std::array<bool, 4> stuck{};
  for (const SensorFault& s : faults_.sensors) {
    if (t < s.at - 1e-9 || t >= s.at + s.duration - 1e-9) continue;
    const int ch = static_cast<int>(s.channel);
    faulted = true;
    switch (s.kind) {
      case SensorFault::Kind::kSpike:
        *value[ch] += s.value;
        break;
      case SensorFault::Kind::kStuck:
        if (!was_stuck_[ch]) held_[ch] = last_clean_[ch];
        stuck[ch] = true;
        *value[ch] = held_[ch];
        break;
      case SensorFault::Kind::kDropout:
        *value[ch] = 0.0;
        break;
      case SensorFault::Kind::kOutOfRange:
        *value[ch] = s.value;
        break;
    }
  }
  for (int ch = 0; ch < 4; ++ch) {
    if (!stuck[ch] && !faulted) last_clean_[ch] = *value[ch];
    was_stuck_[ch] = stuck[ch];
  }
  faulted_sensor_samples_ += faulted;
}

}  // namespace scara
