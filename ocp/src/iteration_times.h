// The durations of a solver's last Ipopt iterations, over its solves, in fixed storage (private to
// ocp/src/): a quantile of them predicts how long a solve's next iteration takes before the solve has timed
// one of its own, and bounds it when the solve's own were shorter (docs/performance.md "The real-time
// levers").
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "scara/common/error.h"

namespace scara::internal {

class IterationTimes {
 public:
  static constexpr int kCapacity = 256;

  // One iteration's duration, s; once kCapacity are held, the oldest falls out.
  void Record(double seconds) {
    times_[next_] = seconds;
    next_ = (next_ + 1) % kCapacity;
    count_ = std::min(count_ + 1, kCapacity);
  }
  int size() const { return count_; }

  // The q-quantile of the durations held, 0 <= q <= 1: the ceil(q n)-th smallest of the n (the smallest for
  // q = 0); 0 when none is held. Sorts a copy on the stack: no allocation.
  double Quantile(double q) const {
    SCARA_THROW_UNLESS(q >= 0 && q <= 1, "IterationTimes::Quantile: q in [0, 1] expected, got " << q);
    if (count_ == 0) return 0;
    std::array<double, kCapacity> sorted;
    std::copy(times_.begin(), times_.begin() + count_, sorted.begin());
    const int rank = std::max(1, static_cast<int>(std::ceil(q * count_)));
    std::nth_element(sorted.begin(), sorted.begin() + (rank - 1), sorted.begin() + count_);
    return sorted[rank - 1];
  }

 private:
  std::array<double, kCapacity> times_{};
  int count_ = 0, next_ = 0;
};

}  // namespace scara::internal
