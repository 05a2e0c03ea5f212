// Order statistics for timing and run summaries.
#pragma once

#include <vector>

namespace scara {

// The q-quantile (0 <= q <= 1) of `values` by the nearest-rank method (the smallest value with at least
// q * n values at or below it); 0 for an empty set.
double Quantile(std::vector<double> values, double q);

}  // namespace scara
