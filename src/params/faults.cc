#include "scara/params/faults.h"

#include <cmath>

#include "scara/common/error.h"
#include "yaml_reader.h"

namespace scara {
namespace {

using internal::YamlValue;

double Probability(const YamlValue& v) {
  const double p = v.Number();
  if (!(p >= 0 && p <= 1)) v.Fail("must be a probability in [0, 1]");
  return p;
}

double Seconds(const YamlValue& v, double max) {
  const double s = v.Number();
  if (!(s >= 0 && s <= max)) v.Fail("must lie in [0, " + std::to_string(max) + "] s");
  return s;
}

LinkDirectionFaults ReadDirection(const YamlValue& v) {
  v.AllowOnly({"loss", "duplicate", "corrupt", "delay", "jitter", "reorder"});
  LinkDirectionFaults d;
  // Every key is optional here: a fault file names only the faults it injects.
  if (v.Has("loss")) d.loss = Probability(v.At("loss"));
  if (v.Has("duplicate")) d.duplicate = Probability(v.At("duplicate"));
  if (v.Has("corrupt")) d.corrupt = Probability(v.At("corrupt"));
  if (v.Has("delay")) d.delay = Seconds(v.At("delay"), 1.0);
  if (v.Has("jitter")) d.jitter = Seconds(v.At("jitter"), 1.0);
  if (v.Has("reorder")) d.reorder = Probability(v.At("reorder"));
  return d;
}

template <typename E>
E ReadWord(const YamlValue& v) {
  const std::optional<E> e = ParseEnum<E>(v.String());
  if (!e) v.Fail("expected " + EnumNameChoice<E>());
  return *e;
}

}  // namespace

FaultParams ParseFaultFile(const std::string& text, const std::string& name) {
  const YamlValue root = internal::ParseYaml(text, name);
  root.AllowOnly({"seed", "link", "sensors"});
  FaultParams f;
  f.name = name;
  const std::int64_t seed = root.At("seed").Integer();
  if (seed < 0) root.At("seed").Fail("must be a whole number >= 0");
  f.seed = static_cast<std::uint64_t>(seed);
  if (root.Has("link")) {
    const YamlValue link = root.At("link");
    link.AllowOnly({"to_robot", "to_controller", "bursts"});
    if (link.Has("to_robot")) f.to_robot = ReadDirection(link.At("to_robot"));
    if (link.Has("to_controller")) f.to_controller = ReadDirection(link.At("to_controller"));
    if (link.Has("bursts")) {
      const YamlValue bursts = link.At("bursts");
      if (!bursts.node().IsSequence()) bursts.Fail("expected a list of {at, samples, direction}");
      for (std::size_t i = 0; i < bursts.node().size(); ++i) {
        const YamlValue b = bursts.Index(i, bursts.node().size(), "a burst");
        b.AllowOnly({"at", "samples", "direction"});
        LossBurst burst;
        burst.at = Seconds(b.At("at"), 3600);
        const std::int64_t n = b.At("samples").Integer();
        if (n < 1 || n > 100000) b.At("samples").Fail("must lie in [1, 100000] samples");
        burst.samples = static_cast<int>(n);
        const std::string dir = b.At("direction").String();
        if (dir == "both") {
        } else if (dir == "to_robot") {
          burst.to_controller = false;
        } else if (dir == "to_controller") {
          burst.to_robot = false;
        } else {
          b.At("direction").Fail("expected 'both', 'to_robot' or 'to_controller'");
        }
        f.bursts.push_back(burst);
      }
    }
  }
  if (root.Has("sensors")) {
    const YamlValue sensors = root.At("sensors");
    if (!sensors.node().IsSequence()) sensors.Fail("expected a list of {at, duration, kind, channel, value}");
    for (std::size_t i = 0; i < sensors.node().size(); ++i) {
      const YamlValue s = sensors.Index(i, sensors.node().size(), "a sensor fault");
      s.AllowOnly({"at", "duration", "kind", "channel", "value"});
      SensorFault fault;
      fault.at = Seconds(s.At("at"), 3600);
      fault.duration = Seconds(s.At("duration"), 3600);
      if (fault.duration <= 0) s.At("duration").Fail("must be > 0 s");
      fault.kind = ReadWord<SensorFault::Kind>(s.At("kind"));
      fault.channel = ReadWord<SensorFault::Channel>(s.At("channel"));
      const bool needs_value =
          fault.kind == SensorFault::Kind::kSpike || fault.kind == SensorFault::Kind::kOutOfRange;
      if (needs_value) {
        fault.value = s.At("value").Number();
      } else if (s.Has("value")) {
        s.At("value").Fail("a " + std::string(ToString(fault.kind)) + " fault takes no value");
      }
      f.sensors.push_back(fault);
    }
  }
  return f;
}

FaultParams LoadFaultFile(const std::string& path) {
  return ParseFaultFile(internal::ReadTextFile(path), path);
}

}  // namespace scara
