// The last N values of a stream in fixed storage, for the statistics a real-time loop keeps over a window
// (a mean, a minimum, a quantile): nothing is allocated once it exists.
#pragma once

#include <algorithm>
#include <array>

namespace scara {

template <typename T, int N>
class RingWindow {
  static_assert(N > 0, "RingWindow: N > 0 expected");

 public:
  static constexpr int kCapacity = N;

  // Adds v; once N are held, the oldest falls out. Returns the value it replaced (T{} while filling).
  T Add(const T& v) {
    const T replaced = values_[next_];
    values_[next_] = v;
    next_ = (next_ + 1) % N;
    count_ = std::min(count_ + 1, N);
    return replaced;
  }
  int size() const { return count_; }
  bool empty() const { return count_ == 0; }
  // The values held, in no particular order.
  const T* begin() const { return values_.data(); }
  const T* end() const { return values_.data() + count_; }

 private:
  std::array<T, N> values_{};
  int next_ = 0, count_ = 0;
};

}  // namespace scara
