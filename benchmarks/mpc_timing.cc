// Closed-loop timing of the NMPC: the reference scenarios on the full plant (tilt_recovery, push,
// and edge_setpoint, where the workspace constraint is active), over several plant seeds, every solve timed
// by the wall clock; each seed's run once per configuration, one after the other, so that the configurations
// are compared on the same machine state:
//   baseline  the problem of N = 25 uniform intervals of 0.03 s with the hard workspace, Ipopt 3.11's own
//             timing statistics on (ocp/src/ipopt_timers.h), Ipopt's recalc_y at its default (no), no
//             preparation of the next solve between samples (control.mpc.prepare_next_solve false), the
//             warm start as shifted (control.mpc.warm_start_feedback false, no advanced step), the robot
//             file as given otherwise
//   current   the project's executables as they run (Ipopt's timers off), the robot file as given, plus
//             --ipopt options
// (and, with --cold yes, `current` with every solve cold; with --variant-ipopt, `variant`: `current` with those
// Ipopt options as well, so that an option is compared with the default in the same run; with --variant-config
// FILE, `variant`: `current` with the control section of FILE, the plant and the model as before, so that a
// setting of the robot file is compared in the same run). Then the threaded
// mode (the solver in its own thread, the loop paced to the wall clock) on tilt_recovery, with the age of the
// plans the loop applied and the loop's own timing. Prints tables and writes JSON and the raw solve times (for
// scripts/plot_mpc_timing.py). The deadline is lifted (max_solve_time 1 s) so that the natural distribution
// is seen; the columns "> T" count the solves that would have missed the 2 ms sample period.
// Usage: mpc_timing [--duration S] [--out DIR] [--scenario tilt_recovery|push|edge_setpoint]
//                   [--seeds FIRST-LAST] [--config FILE] [--cold yes|no] [--threaded yes|no]
//                   [--ipopt name=value]... [--variant-ipopt name=value]... [--variant-config FILE]
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "../ocp/src/ipopt_timers.h"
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

// One configuration of the comparison.
// The baseline's problem: N uniform intervals, s.
constexpr int kBaselineHorizon = 25;
constexpr double kBaselineInterval = 0.03;

struct Variant {
  std::string name;
  bool ipopt_timing = false;  // Ipopt 3.11's own timers (getrusage, gettimeofday) on
  bool warm = true;
  bool with_overrides = false;  // the --ipopt options apply
  bool prepare_next_solve = true;  // control.mpc.prepare_next_solve (as the robot file has it when true)
  bool baseline_problem = false;   // N = 25 x 0.03 s and the hard workspace in place of the robot file's
  bool with_variant = false;       // the --variant-ipopt options apply (after --ipopt)
};

// The solves of one scenario under one configuration, pooled over the seeds.
struct Pool {
  std::vector<scara::MpcSolveRecord> records;
  int runs = 0, balanced = 0;
  double callback_seconds = 0, solve_seconds = 0;
};

bool ParseSeeds(const std::string& text, int* first, int* last) {
  const std::size_t dash = text.find('-');
  try {
    std::size_t used = 0;
    *first = std::stoi(text.substr(0, dash), &used);
    if (used != (dash == std::string::npos ? text.size() : dash)) return false;
    *last = *first;
    if (dash != std::string::npos) {
      *last = std::stoi(text.substr(dash + 1), &used);
      if (used != text.size() - dash - 1) return false;
    }
  } catch (const std::exception&) {
    return false;
  }
  return *first >= 0 && *last >= *first;
}

}  // namespace

int main(int argc, char** argv) {
  double duration = 6.0;
  std::string out_dir = "out/bench";
  std::vector<std::pair<std::string, std::string>> ipopt, variant_ipopt;
  std::string only;
  std::string config = SCARA_SOURCE_DIR "/config/scara.yaml", variant_config;
  bool threaded = true;
  bool cold = false;
  int first_seed = 1, last_seed = 1;
  const char* usage =
      "usage: mpc_timing [--duration S] [--out DIR] [--scenario tilt_recovery|push|edge_setpoint] "
      "[--seeds FIRST-LAST] [--config FILE] [--cold yes|no] [--threaded yes|no] [--ipopt name=value]... "
      "[--variant-ipopt name=value]... [--variant-config FILE]\n";
  if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::cout << usage;
    return 0;
  }
  if ((argc - 1) % 2 != 0) {
    std::cerr << "mpc_timing: every option takes one value, got " << argc - 1 << " arguments\n" << usage;
    return 2;
  }
  const auto yes_no = [](const std::string& option, const std::string& v, bool* out) {
    if (v != "yes" && v != "no") {
      std::cerr << "mpc_timing: " << option << " expects yes or no, got '" << v << "'\n";
      return false;
    }
    *out = v == "yes";
    return true;
  };
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--duration") {
      duration = std::stod(argv[i + 1]);
    } else if (a == "--out") {
      out_dir = argv[i + 1];
    } else if (a == "--ipopt" || a == "--variant-ipopt") {  // name=value, an Ipopt option (repeatable)
      const std::string kv = argv[i + 1];
      const std::size_t eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) {
        std::cerr << "mpc_timing: " << a << " expects name=value, got '" << kv << "'\n";
        return 2;
      }
      (a == "--ipopt" ? ipopt : variant_ipopt).emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
    } else if (a == "--scenario") {
      only = argv[i + 1];
      if (only != "tilt_recovery" && only != "push" && only != "edge_setpoint") {
        std::cerr << "mpc_timing: --scenario expects tilt_recovery, push or edge_setpoint, got '" << only
                  << "'\n";
        return 2;
      }
    } else if (a == "--seeds") {
      if (!ParseSeeds(argv[i + 1], &first_seed, &last_seed)) {
        std::cerr << "mpc_timing: --seeds expects FIRST-LAST or one seed (whole numbers >= 0, FIRST <= LAST), got '"
                  << argv[i + 1] << "'\n";
        return 2;
      }
    } else if (a == "--config") {
      config = argv[i + 1];
    } else if (a == "--variant-config") {
      variant_config = argv[i + 1];
    } else if (a == "--threaded") {
      if (!yes_no(a, argv[i + 1], &threaded)) return 2;
    } else if (a == "--cold") {
      if (!yes_no(a, argv[i + 1], &cold)) return 2;
    } else {
      std::cerr << "mpc_timing: unknown argument '" << a << "'\n" << usage;
      return 2;
    }
  }
  scara::RobotFile robot = scara::LoadRobotFile(config);
  robot.control.mpc.solver.max_solve_time = 1.0;
  scara::ControlParams variant_control = robot.control;
  if (!variant_config.empty()) {
    variant_control = scara::LoadRobotFile(variant_config).control;
    variant_control.mpc.solver.max_solve_time = 1.0;
  }
  const bool with_variant = !variant_ipopt.empty() || !variant_config.empty();
  const double T = robot.control.sample_period;
  const scara::FrictionCompensation friction(
      scara::MakeFrictionCompensationModel(robot.control.friction_compensation));
  std::ofstream json_file(out_dir + "/mpc_timing.json");
  std::ofstream raw(out_dir + "/mpc_solve_times.csv");
  if (!json_file || !raw) {
    std::cerr << "mpc_timing: cannot write to " << out_dir << " (does it exist?)\n";
    return 1;
  }
  raw << "scenario,config,seed,start,status,solve_time,iterations,callback_time,workspace_slack\n";
  const scara::MpcParams& m = robot.control.mpc;
  const std::string solver =
      std::string("Ipopt 3.11.9, ") +
      (m.solver.linear_solver == scara::MpcParams::LinearSolver::kLdl ? "SuiteSparse LDL (as MA27)"
                                                               : "MUMPS 5.5 (sequential)") +
      (m.solver.hessian == scara::MpcParams::Hessian::kGaussNewton ? ", Gauss-Newton Hessian"
       : m.solver.hessian == scara::MpcParams::Hessian::kExact     ? ", exact Hessian"
                                                            : ", L-BFGS");
  scara::Json json{{"machine", {{"cpu", CpuModel()}, {"hardware_threads", std::thread::hardware_concurrency()}}},
                   {"solver", solver},
                   {"horizon", m.problem.horizon},
                   {"interval", m.problem.interval},
                   {"first_interval", m.problem.first_interval_s()},
                   {"sample_period", T},
                   {"seeds", {first_seed, last_seed}},
                   {"runs", scara::Json::array()},
                   {"threaded", scara::Json::array()}};
  std::vector<Variant> variants{{"baseline", true, true, false, false, true}, {"current", false, true, true, true}};
  if (cold) variants.push_back({"cold", false, false, true, true});
  if (with_variant) variants.push_back({"variant", false, true, true, true, false, true});
  std::cout << "NMPC closed-loop solve times, baseline N = " << kBaselineHorizon << " x " << kBaselineInterval
            << " s hard workspace, current N = " << m.problem.horizon << " x " << m.problem.interval << " s"
            << (m.problem.first_interval_s() != m.problem.interval
                    ? " (the first " + std::to_string(m.problem.first_interval_s()) + " s)"
                    : std::string())
            << (m.problem.workspace_penalty == 0         ? std::string(", hard workspace")
                : m.problem.workspace_penalty_width == 0 ? ", workspace slacks at " + std::to_string(m.problem.workspace_penalty) + " per m"
                                                         : ", smooth workspace penalty " + std::to_string(m.problem.workspace_penalty) +
                                                               " per m over " + std::to_string(m.problem.workspace_penalty_width) + " m")
            << ", sample period " << T * 1e3 << " ms, " << solver << ", " << CpuModel() << ", plant seeds "
            << first_seed << "-" << last_seed << "\n\n"
            << std::left << std::setw(14) << "scenario" << std::setw(10) << "config" << std::right
            << std::setw(7) << "solves" << std::setw(9) << "median" << std::setw(9) << "p90" << std::setw(9)
            << "p99" << std::setw(9) << "p99.9" << std::setw(9) << "max" << std::setw(8) << "p99/T"
            << std::setw(7) << "> T" << std::setw(6) << "iter" << std::setw(7) << "it.p99" << std::setw(6)
            << "cb %" << std::setw(7) << "accept" << std::setw(7) << "max_it" << std::setw(6) << "LQR"
            << std::setw(10) << "balanced" << "\n";
  for (const std::string name : {"tilt_recovery", "push", "edge_setpoint"}) {
    if (!only.empty() && only != name) continue;
    std::map<std::string, Pool> pools;
    for (int seed = first_seed; seed <= last_seed; ++seed) {
      scara::RobotFile r = robot;
      r.plant.seed = static_cast<std::uint64_t>(seed);
      scara::Scenario scenario =
          scara::LoadScenario(SCARA_SOURCE_DIR "/experiments/scenarios/" + name + ".yaml", r);
      scenario.duration = std::min(scenario.duration, duration);
      for (const Variant& v : variants) {
        scara::RobotFile rv = r;
        if (v.with_variant) rv.control = variant_control;
        rv.control.mpc.solver.warm_start = v.warm;
        if (v.baseline_problem) {
          rv.control.mpc.problem.horizon = kBaselineHorizon;
          rv.control.mpc.problem.interval = kBaselineInterval;
          rv.control.mpc.problem.first_interval = kBaselineInterval;
          rv.control.mpc.problem.workspace_penalty = 0;
          rv.control.mpc.solver.warm_start_feedback = false;
          rv.control.mpc.solver.advanced_step = false;
        }
        rv.control.mpc.schedule.prepare_next_solve = v.prepare_next_solve && rv.control.mpc.schedule.prepare_next_solve;
        scara::internal::SetIpoptTimingStatistics(v.ipopt_timing);
        scara::MpcController mpc(rv);
        if (v.baseline_problem) mpc.solver().SetIpoptOption("recalc_y", "no");  // Ipopt's default
        if (v.with_overrides) {
          for (const auto& [k, val] : ipopt) mpc.solver().SetIpoptOption(k, val);
        }
        if (v.with_variant) {
          for (const auto& [k, val] : variant_ipopt) mpc.solver().SetIpoptOption(k, val);
        }
        const scara::ClosedLoopResult result = scara::RunClosedLoop(rv, rv.plant, scenario, mpc, friction);
        scara::internal::SetIpoptTimingStatistics(false);
        Pool& pool = pools[v.name];
        ++pool.runs;
        pool.balanced += result.summary.balanced;
        for (const scara::MpcSolveRecord& rec : mpc.records()) {
          pool.records.push_back(rec);
          raw << name << "," << v.name << "," << seed << "," << (v.warm ? "warm" : "cold") << ","
              << scara::ToString(rec.status) << "," << rec.solve_time << "," << rec.iterations << ","
              << rec.callback_time << "," << rec.workspace_slack << "\n";
        }
      }
    }
    for (const Variant& v : variants) {
      const Pool& pool = pools[v.name];
      const scara::MpcStatistics s = scara::Summarize(pool.records);
      long over = 0;
      for (const scara::MpcSolveRecord& rec : pool.records) over += rec.solve_time > T;
      std::cout << std::fixed << std::setprecision(2) << std::left << std::setw(14) << name << std::setw(10)
                << v.name << std::right << std::setw(7) << s.solves << std::setw(9) << s.time_median * 1e3
                << std::setw(9) << s.time_p90 * 1e3 << std::setw(9) << s.time_p99 * 1e3 << std::setw(9)
                << s.time_p999 * 1e3 << std::setw(9) << s.time_max * 1e3 << std::setw(8) << s.time_p99 / T
                << std::setw(7) << over << std::setw(6) << std::setprecision(0) << s.iterations_median
                << std::setw(7) << s.iterations_p99 << std::setw(6) << 100 * s.callback_share_median
                << std::setw(7) << s.acceptable << std::setw(7) << s.max_iterations << std::setw(6)
                << s.fallbacks << std::setw(10) << (std::to_string(pool.balanced) + "/" + std::to_string(pool.runs))
                << "\n";
      json["runs"].push_back({{"scenario", name},
                              {"config", v.name},
                              {"start", v.warm ? "warm" : "cold"},
                              {"duration_s_per_run", duration},
                              {"runs", pool.runs},
                              {"balanced_runs", pool.balanced},
                              {"solves_over_sample_period", over},
                              {"statistics", scara::ToJson(s, T)}});
    }
    // One line of ratios a / b of the solve-time columns.
    const auto print_ratio = [&](const std::string& a, const std::string& b) {
      const scara::MpcStatistics x = scara::Summarize(pools[a].records), y = scara::Summarize(pools[b].records);
      std::cout << std::left << std::setw(14) << name << std::setw(10) << "ratio" << std::right << std::setw(7) << ""
                << std::setprecision(2) << std::setw(9) << x.time_median / y.time_median << std::setw(9)
                << x.time_p90 / y.time_p90 << std::setw(9) << x.time_p99 / y.time_p99 << std::setw(9)
                << x.time_p999 / y.time_p999 << std::setw(9) << x.time_max / y.time_max << "   (" << a << " / " << b
                << ")\n";
    };
    print_ratio("baseline", "current");
    if (with_variant) print_ratio("current", "variant");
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
    r.control.mpc.schedule.mode = scara::MpcParams::Mode::kThreaded;
    scara::MpcController mpc(r);
    for (const auto& [k, v] : ipopt) mpc.solver().SetIpoptOption(k, v);
    const scara::ClosedLoopResult result = scara::RunClosedLoop(r, r.plant, scenario, mpc, friction);
    const scara::MpcStatistics s = scara::Summarize(mpc.records());
    for (const scara::MpcSolveRecord& rec : mpc.records()) {
      raw << name << ",threaded," << first_seed << ",warm," << scara::ToString(rec.status) << "," << rec.solve_time
          << "," << rec.iterations << "," << rec.callback_time << "\n";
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
               "callbacks, the rest is Ipopt and its linear solver; accept: usable solves at Ipopt's acceptable "
               "level; max_it: solves stopped at max_iterations; LQR: unusable solves, replaced by the "
               "LQR's command; balanced: runs balanced / runs; loop: estimation + controller + compensation per sample; "
               "late: samples that started after their slot; LQR smp: samples served by the LQR)\nwrote "
            << out_dir << "/mpc_timing.json and mpc_solve_times.csv\n";
  return 0;
}
