// A fault file (`robot-server --faults FILE`, docs/realtime.md "Fault injection"): what goes wrong on the
// link and in the sensors, and when. The robot stand-in injects all of it — the link's faults in both
// directions (it sits where the network does: commands are faulted as they arrive, states as they leave) and
// the sensor faults in the values it sends — so the controller runs unchanged. Loaded with the robot file's
// strict rules; every random effect draws from `seed`.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "scara/common/enum_names.h"

namespace scara {

// Random faults of one direction of the link, each per datagram.
struct LinkDirectionFaults {
  double loss = 0;       // probability a datagram is lost
  double duplicate = 0;  // probability it arrives twice
  double corrupt = 0;    // probability one of its bytes is flipped on the way (the CRC catches it)
  double delay = 0;      // s, added to every datagram's transit
  double jitter = 0;     // s, uniform extra transit in [0, jitter]
  double reorder = 0;    // probability it is held back one more sample period (overtaken by the next)
};

// From robot time `at` (s), every datagram of the chosen directions is lost for `samples` sample periods.
struct LossBurst {
  double at = 0;
  int samples = 0;
  bool to_robot = true;
  bool to_controller = true;
};

struct SensorFault {
  enum class Kind { kSpike, kStuck, kDropout, kOutOfRange };
  enum class Channel { kQ1, kQ2, kAlpha, kBeta };
  Kind kind = Kind::kSpike;
  Channel channel = Channel::kAlpha;
  double at = 0;        // s, robot time
  double duration = 0;  // s (a spike: usually one sample)
  double value = 0;     // spike: added (rad); out_of_range: the value sent (rad); stuck, dropout: unused
};
template <>
struct EnumNames<SensorFault::Kind> {
  static constexpr std::array<std::pair<SensorFault::Kind, const char*>, 4> kNames{
      {{SensorFault::Kind::kSpike, "spike"},
       {SensorFault::Kind::kStuck, "stuck"},
       {SensorFault::Kind::kDropout, "dropout"},
       {SensorFault::Kind::kOutOfRange, "out_of_range"}}};
};
template <>
struct EnumNames<SensorFault::Channel> {
  static constexpr std::array<std::pair<SensorFault::Channel, const char*>, 4> kNames{
      {{SensorFault::Channel::kQ1, "q1"},
       {SensorFault::Channel::kQ2, "q2"},
       {SensorFault::Channel::kAlpha, "alpha"},
       {SensorFault::Channel::kBeta, "beta"}}};
};

struct FaultParams {
  std::string name;  // the file
  std::uint64_t seed = 1;
  LinkDirectionFaults to_robot;       // commands
  LinkDirectionFaults to_controller;  // states
  std::vector<LossBurst> bursts;
  std::vector<SensorFault> sensors;
};

// Loads and validates a fault file; scara::Error naming the file, the key and the rule.
FaultParams LoadFaultFile(const std::string& path);
FaultParams ParseFaultFile(const std::string& yaml_text, const std::string& name);

}  // namespace scara
