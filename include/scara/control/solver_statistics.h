// What the NMPC reports of a run: the distribution of its solves and the samples its plans served. Plain
// numbers, filled by MpcController (and benchmarks/), serialised by report/json.h.
#pragma once

#include "scara/params/params.h"

namespace scara {

// The distribution of a run's solves.
struct MpcStatistics {
  long solves = 0, applied = 0, fallbacks = 0, warm = 0;
  long deadline_misses = 0, failures = 0;  // kDeadline; every other unusable status
  // Of them: usable solves that ended at Ipopt's acceptable level, not its tolerance; solves stopped at
  // max_iterations (counted in failures as well).
  long acceptable = 0, max_iterations = 0;
  double time_median = 0, time_p90 = 0, time_p99 = 0, time_p999 = 0, time_max = 0;  // s, wall clock
  double iterations_median = 0, iterations_p99 = 0, iterations_max = 0;
  double callback_share_median = 0;  // of a solve's time spent in our callbacks (the rest: Ipopt + MUMPS)
};

// The order statistics of a sequence of durations (s).
struct DurationQuantiles {
  double median = 0, p99 = 0, max = 0;
};

// The NMPC's account of a whole closed-loop run.
struct MpcRunStatistics {
  MpcParams::Mode mode = MpcParams::Mode::kSynchronous;
  double sample_period = 0;  // s, the loop's (the solve times are also reported as a multiple of it)
  MpcStatistics solves;
  long fallback_samples = 0;  // samples that got the LQR's command (asynchronous, threaded: no usable plan)
  DurationQuantiles plan_age;  // s, asynchronous and threaded: the followed plan's age at each sample
};

}  // namespace scara
