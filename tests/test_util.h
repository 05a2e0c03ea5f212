// Helpers shared by the tests: the default robot file, random states, finite differences.
#pragma once

#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "scara/model/scalar.h"
#include "scara/params/params.h"

namespace scara::testing {

inline std::string DefaultRobotPath() { return SCARA_SOURCE_DIR "/config/scara.yaml"; }

inline std::string DefaultRobotText() {
  std::ifstream in(DefaultRobotPath());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline const RobotFile& DefaultRobot() {
  static const RobotFile file = LoadRobotFile(DefaultRobotPath());
  return file;
}

// A random state with the arm away from its singularities and a moderate tilt.
inline State<double> RandomState(std::mt19937& rng, double tilt = 0.4, double rate = 2.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  State<double> x;
  x[0] = 2.0 * u(rng);
  const double q2 = 0.3 + 2.2 * std::abs(u(rng));
  x[1] = u(rng) > 0 ? q2 : -q2;
  x[2] = tilt * u(rng);
  x[3] = tilt * u(rng);
  for (int i = 4; i < 8; ++i) x[i] = rate * u(rng);
  return x;
}

}  // namespace scara::testing
