// Closed-loop timing of the NMPC: the reference scenarios on the full plant (tilt_recovery, push,
// and edge_setpoint, where the workspace constraint is active), warm-started (the
// default) and cold, every solve timed by the wall clock; then the threaded mode (the solver in its own
// thread, the loop paced to the wall clock) on tilt_recovery, with the age of the plans the loop applied and
// the loop's own timing. Prints tables and writes JSON and the raw solve times (for
// scripts/plot_mpc_timing.py). The deadline is lifted (max_solve_time 1 s) so that the natural distribution
// is seen; the columns "> T" count the solves that would have missed the 2 ms sample period.
// Usage: mpc_timing [--duration S] [--out DIR] [--scenario tilt_recovery|push|edge_setpoint]
//                   [--config FILE] [--threaded yes|no] [--ipopt name=value]...
#include <fstream>
#include <iomanip>
#include <iostream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "scara/common/statistics.h"
#include "scara/control/mpc_controller.h"
#include "scara/params/scenario.h"
#include "scara/report/json.h"
#include "scara/runtime/closed_loop.h"

namespace {

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

}  // namespace

int main(int argc, char** argv) {
  double duration = 6.0;
  std::string out_dir = "out/bench";
  std::vector<std::pair<std::string, std::string>> ipopt;
  std::string only;
  std::string config = SCARA_SOURCE_DIR "/config/scara.yaml";
  bool threaded = true;
  const char* usage =
      "usage: mpc_timing [--duration S] [--out DIR] [--scenario tilt_recovery|push|edge_setpoint] "
      "[--config FILE] [--threaded yes|no] [--ipopt name=value]...\n";
  if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::cout << usage;
    return 0;
  }
  if ((argc - 1) % 2 != 0) {
    std::cerr << "mpc_timing: every option takes one value, got " << argc - 1 << " arguments\n" << usage;
    return 2;
  }
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--duration") {
      duration = std::stod(argv[i + 1]);
    } else if (a == "--out") {
      out_dir = argv[i + 1];
    } else if (a == "--ipopt") {  // name=value, an Ipopt option over the defaults (repeatable)
      const std::string kv = argv[i + 1];
      const std::size_t eq = kv.find('=');
      if (eq == std::string::npos) {
        std::cerr << "mpc_timing: --ipopt expects name=value, got '" << kv << "'\n";
        return 2;
      }
      ipopt.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
    } else if (a == "--scenario") {
      only = argv[i + 1];
      if (only != "tilt_recovery" && only != "push" && only != "edge_setpoint") {
        std::cerr << "mpc_timing: --scenario expects tilt_recovery, push or edge_setpoint, got '" << only
                  << "'\n";
        return 2;
      }
    } else if (a == "--config") {
      config = argv[i + 1];
    } else if (a == "--threaded") {
      const std::string v = argv[i + 1];
      if (v != "yes" && v != "no") {
        std::cerr << "mpc_timing: --threaded expects yes or no, got '" << v << "'\n";
        return 2;
      }
      threaded = v == "yes";
    } else {
      std::cerr << "mpc_timing: unknown argument '" << a
                << "' (expected --duration S, --out DIR, --ipopt name=value, --scenario NAME, --config FILE, --threaded yes|no)\n";
      return 2;
    }
  }
  scara::RobotFile robot = scara::LoadRobotFile(config);
  robot.control.mpc.max_solve_time = 1.0;
  const double T = robot.control.sample_period;
  const scara::FrictionCompensation friction(
      scara::MakeFrictionCompensationModel(robot.control.friction_compensation));
  std::ofstream json_file(out_dir + "/mpc_timing.json");
  std::ofstream raw(out_dir + "/mpc_solve_times.csv");
  if (!json_file || !raw) {
    std::cerr << "mpc_timing: cannot write to " << out_dir << " (does it exist?)\n";
    return 1;
  }
  raw << "scenario,start,solve_time,iterations,callback_time\n";
  const scara::MpcParams& m = robot.control.mpc;
  const std::string solver =
      std::string("Ipopt 3.11.9, ") +
      (m.linear_solver == scara::MpcParams::LinearSolver::kLdl ? "SuiteSparse CAMD + LDL (as MA27)"
                                                               : "MUMPS 5.5 (sequential)") +
      (m.hessian == scara::MpcParams::Hessian::kGaussNewton ? ", Gauss-Newton Hessian"
       : m.hessian == scara::MpcParams::Hessian::kExact     ? ", exact Hessian"
                                                            : ", L-BFGS");
  scara::Json json{{"machine", {{"cpu", CpuModel()}, {"hardware_threads", std::thread::hardware_concurrency()}}},
                   {"solver", solver},
                   {"horizon", m.horizon},
                   {"interval", m.interval},
                   {"sample_period", T},
                   {"runs", scara::Json::array()},
                   {"threaded", scara::Json::array()}};
  std::cout << "NMPC closed-loop solve times, N = " << m.horizon << " x " << m.interval
            << " s, sample period " << T * 1e3 << " ms, " << solver << ", " << CpuModel() << "\n\n"
            << std::left << std::setw(14) << "scenario" << std::setw(6) << "start" << std::right
            << std::setw(7) << "solves" << std::setw(9) << "median" << std::setw(9) << "p90" << std::setw(9)
            << "p99" << std::setw(9) << "p99.9" << std::setw(9) << "max" << std::setw(10) << "p99/T"
            << std::setw(8) << "> T" << std::setw(7) << "iter" << std::setw(8) << "it.p99" << std::setw(8)
            << "cb %" << std::setw(7) << "LQR" << std::setw(10) << "balanced"
            << "\n";
  for (const std::string name : {"tilt_recovery", "push", "edge_setpoint"}) {
    if (!only.empty() && only != name) continue;
    scara::Scenario scenario =
        scara::LoadScenario(SCARA_SOURCE_DIR "/experiments/scenarios/" + name + ".yaml", robot);
    scenario.duration = std::min(scenario.duration, duration);
    for (const bool warm : {true, false}) {
      scara::RobotFile r = robot;
      r.control.mpc.warm_start = warm;
      scara::MpcController mpc(r);
      for (const auto& [k, v] : ipopt) mpc.solver().SetIpoptOption(k, v);
      const scara::ClosedLoopResult result = scara::RunClosedLoop(r, r.plant, scenario, mpc, friction);
      const scara::MpcStatistics s = scara::Summarize(mpc.records());
      long over = 0;
      for (const scara::MpcSolveRecord& rec : mpc.records()) {
        over += rec.solve_time > T;
        raw << name << "," << (warm ? "warm" : "cold") << "," << rec.solve_time << "," << rec.iterations << ","
            << rec.callback_time << "\n";
      }
      std::cout << std::fixed << std::setprecision(2) << std::left << std::setw(14) << name << std::setw(6)
                << (warm ? "warm" : "cold") << std::right << std::setw(7) << s.solves << std::setw(9)
                << s.time_median * 1e3 << std::setw(9) << s.time_p90 * 1e3 << std::setw(9) << s.time_p99 * 1e3
                << std::setw(9) << s.time_p999 * 1e3 << std::setw(9) << s.time_max * 1e3 << std::setw(10)
                << s.time_p99 / T << std::setw(8) << over << std::setw(7) << std::setprecision(0)
                << s.iterations_median << std::setw(8) << s.iterations_p99 << std::setw(8)
                << 100 * s.callback_share_median << std::setw(7) << s.fallbacks << std::setw(10)
                << (result.summary.balanced ? "yes" : "no") << "\n";
      json["runs"].push_back({{"scenario", name},
                              {"start", warm ? "warm" : "cold"},
                              {"duration", scenario.duration},
                              {"balanced", result.summary.balanced},
                              {"solves_over_sample_period", over},
                              {"statistics", scara::ToJson(s, T)}});
    }
  }
  // The threaded mode: wall-clock paced, so it takes the scenario's duration in real time.
  std::cout << "\nthreaded mode (solver thread, loop paced to the wall clock; plan age: controller time from the state a "
               "plan was solved from to the sample it served)\n"
            << std::left << std::setw(14) << "scenario" << std::right << std::setw(7) << "solves" << std::setw(9)
            << "median" << std::setw(9) << "p99" << std::setw(9) << "max" << std::setw(7) << "iter" << std::setw(10)
            << "age med" << std::setw(9) << "age p99" << std::setw(9) << "age max" << std::setw(10) << "loop p99"
            << std::setw(10) << "loop max" << std::setw(7) << "late" << std::setw(10) << "LQR smp" << std::setw(10)
            << "balanced" << "\n";
  for (const std::string name : {"tilt_recovery"}) {
    if (!threaded || (!only.empty() && only != name)) continue;
    scara::Scenario scenario =
        scara::LoadScenario(SCARA_SOURCE_DIR "/experiments/scenarios/" + name + ".yaml", robot);
    scenario.duration = std::min(scenario.duration, duration);
    scara::RobotFile r = robot;
    r.control.mpc.mode = scara::MpcParams::Mode::kThreaded;
    scara::MpcController mpc(r);
    for (const auto& [k, v] : ipopt) mpc.solver().SetIpoptOption(k, v);
    const scara::ClosedLoopResult result = scara::RunClosedLoop(r, r.plant, scenario, mpc, friction);
    const scara::MpcStatistics s = scara::Summarize(mpc.records());
    for (const scara::MpcSolveRecord& rec : mpc.records()) {
      raw << name << ",threaded," << rec.solve_time << "," << rec.iterations << "," << rec.callback_time << "\n";
    }
    const std::vector<double>& ages = mpc.plan_ages();
    const double age50 = scara::Quantile(ages, 0.5), age99 = scara::Quantile(ages, 0.99),
                 age_max = scara::Quantile(ages, 1.0);
    const scara::RunSummary& rs = result.summary;
    std::cout << std::fixed << std::setprecision(2) << std::left << std::setw(14) << name << std::right
              << std::setw(7) << s.solves << std::setw(9) << s.time_median * 1e3 << std::setw(9)
              << s.time_p99 * 1e3 << std::setw(9) << s.time_max * 1e3 << std::setw(7) << std::setprecision(0)
              << s.iterations_median << std::setprecision(1) << std::setw(10) << age50 * 1e3 << std::setw(9)
              << age99 * 1e3 << std::setw(9) << age_max * 1e3 << std::setprecision(3) << std::setw(10)
              << rs.compute_p99 * 1e3 << std::setw(10) << rs.compute_max * 1e3 << std::setw(7) << rs.overruns
              << std::setw(10) << mpc.fallbacks() << std::setw(10) << (rs.balanced ? "yes" : "no") << "\n";
    json["threaded"].push_back(
        {{"scenario", name},
         {"duration", scenario.duration},
         {"balanced", rs.balanced},
         {"lqr_samples", mpc.fallbacks()},
         {"plan_age_s", {{"median", age50}, {"p99", age99}, {"max", age_max}}},
         {"loop_compute_s", {{"median", rs.compute_median}, {"p99", rs.compute_p99}, {"max", rs.compute_max}}},
         {"overruns", rs.overruns},
         {"max_lateness_s", rs.max_lateness},
         {"statistics", scara::ToJson(s, T)}});
  }
  scara::WriteJson(json_file, json);
  std::cout << "\n(ms; \"> T\": solves longer than the sample period; cb %: median share of a solve in our "
               "callbacks, the rest is Ipopt and its linear solver; LQR: unusable solves, replaced by the "
               "LQR's command; loop: estimation + controller + compensation per sample; "
               "late: samples that started after their slot; LQR smp: samples served by the LQR)\nwrote "
            << out_dir << "/mpc_timing.json and mpc_solve_times.csv\n";
  return 0;
}
