// The durations of a solver's last Ipopt iterations, over its solves, in fixed storage (private to
// ocp/src/): a quantile of them predicts how long a solve's next iteration takes before the solve has timed
// one of its own, and bounds it when the solve's own were shorter (docs/performance.md "The real-time
// levers").
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "scara/common/error.h"
#include "scara/common/ring_window.h"

namespace scara::internal {

class IterationTimes {
 public:
  static constexpr int kCapacity = 256;

  // One iteration's duration, s; once kCapacity are held, the oldest falls out.
  void Record(double seconds) { times_.Add(seconds); }
  int size() const { return times_.size(); }

  // The q-quantile of the durations held, 0 <= q <= 1: the ceil(q n)-th smallest of the n (the smallest for
  // q = 0); 0 when none is held. Sorts a copy on the stack: no allocation.
  double Quantile(double q) const {
    SCARA_THROW_UNLESS(q >= 0 && q <= 1, "IterationTimes::Quantile: q in [0, 1] expected, got " << q);
    if (times_.empty()) return 0;
    const int n = times_.size();
    std::array<double, kCapacity> sorted;
    std::copy(times_.begin(), times_.end(), sorted.begin());
    const int rank = std::max(1, static_cast<int>(std::ceil(q * n)));
    std::nth_element(sorted.begin(), sorted.begin() + (rank - 1), sorted.begin() + n);
    return sorted[rank - 1];
  }

 private:
  RingWindow<double, kCapacity> times_;
};

}  // namespace scara::internal
