// Comparing a result's JSON with a fixture file of tests/data/: every field of the fixture must come again,
// in the same order, with the same value (numbers to 1e-6 relative, the 6 or 10 digits the fixtures have),
// except wall-clock timings (present, values not compared); fields the fixture lacks are listed in kAdded.
#pragma once

#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "scara/report/json.h"

namespace scara::testing {

// Fields whose values are wall-clock timings: present in both, values not compared.
inline const std::set<std::string> kWallClock = {"compute_time_s", "solve_time_s", "solve_time_over_sample_period",
                                          "callback_share_median"};
// Fields the summaries have beyond the fixtures' (docs/control.md "Command line").
inline const std::set<std::string> kAdded = {"balance_criterion", "fall_time", "limit_cycle_amplitude",
                                              "rms_pivot_error", "peak_torque"};

inline Json ReadFixture(const std::string& name) {
  std::ifstream in(std::string(SCARA_SOURCE_DIR) + "/tests/data/" + name);
  EXPECT_TRUE(in.good()) << name;
  return Json::parse(in);
}

// Compares `actual` with `expected` at `path`, recursively.
inline void ExpectSameFields(const Json& expected, const Json& actual, const std::string& path) {
  if (expected.is_number()) {
    ASSERT_TRUE(actual.is_number()) << path << ": " << actual;
    const double e = expected.get<double>(), a = actual.get<double>();
    EXPECT_NEAR(a, e, 1e-6 * std::max(1.0, std::abs(e))) << path;
    return;
  }
  ASSERT_EQ(expected.type_name(), std::string(actual.type_name())) << path;
  if (expected.is_object()) {
    std::vector<std::string> expected_keys, actual_keys;
    for (const auto& [k, v] : expected.items()) expected_keys.push_back(k);
    for (const auto& [k, v] : actual.items()) {
      if (!kAdded.count(k)) actual_keys.push_back(k);
    }
    ASSERT_EQ(actual_keys, expected_keys) << path;
    for (const std::string& k : expected_keys) {
      if (!kWallClock.count(k)) ExpectSameFields(expected[k], actual[k], path + "." + k);
    }
  } else if (expected.is_array()) {
    ASSERT_EQ(actual.size(), expected.size()) << path;
    for (std::size_t i = 0; i < expected.size(); ++i) {
      ExpectSameFields(expected[i], actual[i], path + "[" + std::to_string(i) + "]");
    }
  } else {
    EXPECT_EQ(actual, expected) << path;
  }
}

}  // namespace scara::testing
