// `scara-balance identify friction` and `identify inertia`: the identification experiments on a robot (the
// simulated robot of a robot file, or with --robot a robot over the link) or, for friction, a recorded
// measurement file; their fits, a parameter file the controllers read, and with --plots the data, a JSON
// summary and the figures (docs/identification.md).
#include <unistd.h>

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>

#include "commands.h"
#include "scara/common/error.h"
#include "scara/ident/friction_identification.h"
#include "scara/ident/inertia_identification.h"
#include "scara/io/csv.h"
#include "scara/params/params.h"
#include "scara/report/json.h"
#include "scara/runtime/realtime.h"
#include "scara/runtime/robot_run.h"

namespace scara::cli {
namespace {

std::function<int()> AddIdentifyFriction(CLI::App& cmd) {
  struct Options {
    std::string params = "config/scara.yaml";
    std::string robot;
    bool rearm = false;
    std::string measurements;
    std::string output;
    std::string plots;
    std::string polygon = "anchored";
    double sticking_velocity = PolygonFitOptions{}.sticking_velocity;
    FrictionIdentificationOptions plan;
  };
  auto o = std::make_shared<Options>();
  CLI::App* fr = cmd.add_subcommand(
      "friction",
      "Constant-torque friction runs and breakaway ramps on the robot (Fig. 4), or a recorded measurement "
      "file, and a Ceres fit of the 5-segment polygon (Fig. 5)");
  CLI::Option* params =
      fr->add_option("--params", o->params,
                     "Robot parameter file (YAML): the limits, safe stop and sample period; without --robot its "
                     "simulated robot is measured")
          ->capture_default_str();
  CLI::Option* robot = AddArmRobotOptions(*fr, &o->robot, &o->rearm, "Measure");
  fr->add_option("--measurements", o->measurements,
                 "Fit this friction measurement file (CSV, as written to --plots DIR/measurements.csv) instead "
                 "of measuring")
      ->excludes(params)
      ->excludes(robot);
  fr->add_option(
        "--output", o->output,
        "Friction file to write (YAML with friction_compensation: joint1/joint2 polygons), usable as "
        "`scara-balance run --friction FILE`")
      ->required();
  fr->add_option("--plots", o->plots,
                 "Folder for measurements.csv (steady and breakaway runs), means.csv, polygon.csv, summary.json and the "
                 "figure friction_identification.png (Figs. 4 and 5)");
  fr->add_option("--polygon", o->polygon,
                 "anchored: the middle segment rises to the measured breakaway torque at +-sticking velocity "
                 "(for control); paper: fitted to the steady data alone, free inner breakpoints (Fig. 5)")
      ->check(CLI::IsMember(EnumNameList<PolygonKind>()))
      ->capture_default_str();
  fr->add_option("--sticking-velocity", o->sticking_velocity,
                 "rad/s, anchored polygon: where the middle segment reaches the breakaway torque")
      ->capture_default_str();
  fr->add_option("--repeats", o->plan.repeats, "Runs per torque level and direction, and per breakaway start angle")
      ->capture_default_str();
  fr->add_option("--levels", o->plan.levels, "Constant torque levels per joint (from just above the Coulomb level "
                                             "of plant.friction to what gives about 1 rad/s)")
      ->capture_default_str();
  fr->add_option("--breakaway-positions", o->plan.breakaway_positions,
                 "Breakaway start angles per joint, direction and repeat, spread over the joint range")
      ->capture_default_str();
  fr->add_option("--breakaway-ramp", o->plan.breakaway_ramp, "N m/s, the breakaway torque ramp")
      ->capture_default_str();
  return [o]() {
    FrictionIdentificationOptions options = o->plan;
    options.polygon = *ParseEnum<PolygonKind>(o->polygon);
    options.fit.sticking_velocity = o->sticking_velocity;
    FrictionIdentification id;
    if (!o->measurements.empty()) {
      id = FitFrictionMeasurements(ReadFrictionMeasurements(o->measurements), o->measurements, options);
    } else {
      const RobotFile robot = LoadRobotFile(o->params);
      // Progress: one line per run on stderr on a robot or a terminal; the estimate before the first run.
      const bool lines = !o->robot.empty() || isatty(STDERR_FILENO);
      options.progress = [lines](const RunProgress& p) {
        if (p.index == 0) {
          std::cout << std::fixed << std::setprecision(1) << "identify friction: " << p.total
                    << " runs, expected " << p.remaining / 60 << " min of robot time" << std::endl;
        }
        if (lines) {
          std::cerr << std::fixed << std::setprecision(0) << "[" << p.index + 1 << "/" << p.total << "] " << p.run
                    << "; " << p.elapsed << " s elapsed, about " << p.remaining << " s left" << std::endl;
        }
      };
      options.session.interrupt = &InstallStopSignals();
      if (o->robot.empty()) {
        id = IdentifyFriction(robot, options);
      } else {
        // A stop mid-campaign returns with the runs so far (handled below), not through OnArmRobot.
        const int code = OnArmRobot(robot, o->robot, o->rearm, "identify friction",
                                    [&](RobotInterface& arm) { id = IdentifyFriction(robot, arm, o->robot, options); });
        if (code != 0) return code;
      }
    }
    OutputFiles files;
    if (!id.fitted()) {
      // Stopped: the runs measured so far are kept (in --plots, or beside --output), and no friction file.
      const std::string path = o->plots.empty() ? o->output + ".measurements.csv" : o->plots + "/measurements.csv";
      if (!o->plots.empty()) std::filesystem::create_directories(o->plots);
      WriteFrictionMeasurements(files.Add(path), id.data);
      if (!o->plots.empty()) WriteJson(files.Add(o->plots + "/summary.json"), ToJson(id));
      files.Commit();
      const FrictionCampaign& c = *id.campaign;
      std::cerr << "identify friction: " << c.stop->message << "\n"
                << "identify friction: " << c.runs_done << " of " << c.runs_planned << " runs written to " << path
                << " (refit with --measurements once complete); no friction file written\n";
      return ExitCode(c.stop->reason);
    }
    WriteFrictionFile(files.Add(o->output), id);
    if (!o->plots.empty()) {
      std::filesystem::create_directories(o->plots);
      WriteFrictionMeasurements(files.Add(o->plots + "/measurements.csv"), id.data);
      WriteFrictionMeansCsv(files.Add(o->plots + "/means.csv"), id);
      WritePolygonCsv(files.Add(o->plots + "/polygon.csv"), id);
      WriteJson(files.Add(o->plots + "/summary.json"), ToJson(id));
    }
    files.Commit();
    if (id.campaign) {
      std::cout << std::fixed << std::setprecision(1) << "campaign on " << id.campaign->robot << ": "
                << id.campaign->runs_done << " runs, " << id.campaign->duration << " s of robot time, "
                << id.campaign->wall_time << " s on the wall clock\n";
    }
    std::cout.unsetf(std::ios::floatfield);
    for (int j = 0; j < 2; ++j) {
      std::cout << std::setprecision(4) << "joint " << j + 1 << ": " << id.means[j].size()
                << " torque levels fitted, rms residual " << id.fits[j].rms_residual << " N m";
      if (id.polygon == PolygonKind::kAnchored) {
        std::cout << ", breakaway " << -id.breakaway[j].negative << " / +" << id.breakaway[j].positive << " N m";
      }
      std::cout << "\n";
    }
    std::cout << "wrote " << o->output << (o->plots.empty() ? "" : " and " + o->plots + "/") << "\n";
    if (!o->plots.empty()) {
      DrawPlots("plot_friction.py", {o->plots, o->plots + "/friction_identification.png"});
    }
    return 0;
  };
}

std::function<int()> AddIdentifyInertia(CLI::App& cmd) {
  struct Options {
    std::string params = "config/scara.yaml";
    std::string output;
    std::string plots;
    std::string noise = "0,1e-4,1e-3,3e-3,1e-2";
    double duration = ExcitationOptions{}.duration;
    std::string robot;
    bool rearm = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* in = cmd.add_subcommand(
      "inertia",
      "Base inertial parameters of the arm (incl. reflected rotor inertia) from an exciting trajectory on the "
      "plant, by Ceres least squares; compared with the plant's true values, and their error against angle "
      "noise");
  in->add_option("--params", o->params,
                 "Robot parameter file (YAML): the nominal model, limits and safe stop; without --robot its "
                 "simulated robot is measured, and its plant's values are the comparison")
      ->capture_default_str();
  AddArmRobotOptions(*in, &o->robot, &o->rearm, "Drive");
  in->add_option("--output", o->output, "YAML file for the identified base parameters (from the encoders)")
      ->required();
  in->add_option("--plots", o->plots,
                 "Folder for noise_sweep.csv, summary.json and the figure inertia_identification.png");
  in->add_option("--noise", o->noise,
                 "Angle noise levels of the sweep, rad, comma-separated (added to the encoder angles; the sweep "
                 "also runs noise-free on the exact angles)")
      ->capture_default_str();
  in->add_option("--duration", o->duration, "Length of the exciting trajectory, s")->capture_default_str();
  return [o]() {
    // An empty list: the sweep on the exact angles alone.
    const std::vector<double> noise =
        o->noise.empty() ? std::vector<double>{} : ParseNumberList(o->noise, "--noise", 0.0, 0.1, "rad");
    const RobotFile robot = LoadRobotFile(o->params);
    ExcitationOptions excitation;
    excitation.duration = o->duration;
    InertiaIdentification id;
    if (o->robot.empty()) {
      id = IdentifyInertia(robot, excitation, InertiaFitOptions{}, /*sweep_noise=*/!o->plots.empty(), noise);
    } else {
      // On a robot the sweep adds its noise to the encoders only (no exact angles there).
      const int code = OnArmRobot(robot, o->robot, o->rearm, "identify inertia", [&](RobotInterface& arm) {
        id = IdentifyInertia(robot, arm, o->robot, excitation, InertiaFitOptions{}, !o->plots.empty(), noise);
      });
      if (code != 0) return code;
    }
    OutputFiles files;
    WriteInertiaFile(files.Add(o->output), id);
    if (!o->plots.empty()) {
      std::filesystem::create_directories(o->plots);
      WriteNoiseSweepCsv(files.Add(o->plots + "/noise_sweep.csv"), id);
      WriteJson(files.Add(o->plots + "/summary.json"), ToJson(id));
    }
    files.Commit();
    const Eigen::Vector4d& truth = id.true_theta;
    std::cout << std::setprecision(4);
    for (int i = 0; i < 4; ++i) {
      std::cout << "theta_" << i + 1 << " = " << id.fit.theta[i] << " +- " << id.fit.theta_std[i]
                << " kg m^2 (true " << truth[i] << ", " << 100 * (id.fit.theta[i] - truth[i]) / truth[i] << " %)\n";
    }
    for (const InertiaIdentification::SweepCase& k : id.noise_sweep) {
      std::cout << k.sensing << " angles, noise " << k.noise << " rad: worst error "
                << 100 * k.WorstRelativeError(truth) << " %\n";
    }
    std::cout << "wrote " << o->output << (o->plots.empty() ? "" : " and " + o->plots + "/") << "\n";
    if (!o->plots.empty()) DrawPlots("plot_inertia.py", {o->plots, o->plots + "/inertia_identification.png"});
    return 0;
  };
}

}  // namespace

std::function<int()> AddIdentifyCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("identify", "Identification on the plant: friction, inertial parameters");
  cmd->require_subcommand(1);
  auto friction = AddIdentifyFriction(*cmd);
  auto inertia = AddIdentifyInertia(*cmd);
  return [cmd, friction, inertia]() {
    if (cmd->got_subcommand("friction")) return friction();
    return inertia();
  };
}

}  // namespace scara::cli
