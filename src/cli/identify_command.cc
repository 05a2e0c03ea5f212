// `scara-balance identify friction` and `identify inertia`: the identification experiments on the plant (or,
// for friction, a recorded measurement file), their fits, a parameter file the controllers read, and with
// --plots the data, a JSON summary and the figures (docs/identification.md).
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.h"
#include "scara/common/error.h"
#include "scara/common/parse.h"
#include "scara/ident/friction_measurement.h"
#include "scara/ident/inertia_identification.h"
#include "scara/ident/polygon_fit.h"
#include "scara/io/csv.h"
#include "scara/params/params.h"

namespace scara::cli {
namespace {

void WritePolygonYaml(std::ostream& yaml, const std::array<PolygonFit, 2>& fits, const std::string& origin) {
  yaml << std::setprecision(8)
       << "# Friction polygons (5 segments per joint, joint side) identified by `scara-balance identify "
          "friction`\n"
       << "# from " << origin << ".\n"
       << "friction_compensation:\n";
  for (int j = 0; j < 2; ++j) {
    yaml << "  joint" << j + 1 << ": {velocity: [";
    for (int k = 0; k < 6; ++k) yaml << (k ? ", " : "") << fits[j].polygon.velocity[k];
    yaml << "], torque: [";
    for (int k = 0; k < 6; ++k) yaml << (k ? ", " : "") << fits[j].polygon.torque[k];
    yaml << "]}   # rad/s, N m\n";
  }
}

std::function<int()> AddIdentifyFriction(CLI::App& cmd) {
  struct Options {
    std::string params = "config/scara.yaml";
    std::string measurements;
    std::string output;
    std::string plots;
    std::string polygon = "anchored";
    double sticking_velocity = PolygonFitOptions{}.sticking_velocity;
    int repeats = 3;
  };
  auto o = std::make_shared<Options>();
  CLI::App* fr = cmd.add_subcommand(
      "friction",
      "Constant-torque friction runs and breakaway ramps on the plant (Fig. 4), or a recorded measurement "
      "file, and a Ceres fit of the 5-segment polygon (Fig. 5)");
  CLI::Option* params = fr->add_option("--params", o->params, "Robot parameter file (YAML); its plant is measured")
                            ->capture_default_str();
  fr->add_option("--measurements", o->measurements,
                 "Fit this friction measurement file (CSV, as written to --plots DIR/measurements.csv) instead "
                 "of measuring the plant")
      ->excludes(params);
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
      ->check(CLI::IsMember({"anchored", "paper"}))
      ->capture_default_str();
  fr->add_option("--sticking-velocity", o->sticking_velocity,
                 "rad/s, anchored polygon: where the middle segment reaches the breakaway torque")
      ->capture_default_str();
  fr->add_option("--repeats", o->repeats, "Runs of the plant per joint (each with its own friction variation)")
      ->capture_default_str();
  return [o]() {
    SCARA_THROW_UNLESS(o->repeats >= 1 && o->repeats <= 100,
                       "--repeats: must lie in [1, 100], got " << o->repeats);
    SCARA_THROW_UNLESS(o->sticking_velocity > 0, "--sticking-velocity: must be > 0 rad/s, got "
                                                     << o->sticking_velocity);
    FrictionMeasurements data;
    std::string origin;
    if (!o->measurements.empty()) {
      data = ReadFrictionMeasurements(o->measurements);
      origin = "the measurement file " + o->measurements;
    } else {
      const RobotFile robot = LoadRobotFile(o->params);
      SCARA_THROW_UNLESS(robot.plant.friction.enabled,
                         o->params << ": key 'plant.friction' is 'none': there is no friction to identify");
      for (int j = 0; j < 2; ++j) {
        FrictionMeasurementPlan plan = DefaultFrictionMeasurementPlan(robot, j);
        plan.repeats = o->repeats;
        for (const FrictionPoint& p : MeasureFriction(robot.plant, j, plan)) data.steady.push_back(p);
        if (o->polygon == "anchored") {
          for (const BreakawayPoint& p : MeasureBreakaway(robot.plant, j, plan)) data.breakaway.push_back(p);
        }
      }
      origin = "the plant of " + o->params + ", " + std::to_string(o->repeats) + " repeats";
    }
    const std::string source = o->measurements.empty() ? o->params : o->measurements;
    std::array<std::vector<FrictionSample>, 2> means;
    std::array<BreakawayTorque, 2> breakaway;
    std::array<PolygonFit, 2> fits;
    PolygonFitOptions fit_options;
    fit_options.sticking_velocity = o->sticking_velocity;
    for (int j = 0; j < 2; ++j) {
      const std::string what = source + ", joint " + std::to_string(j + 1);
      means[j] = MeanSamples(data.steady, j);
      if (o->polygon == "anchored") {
        breakaway[j] = MeanBreakaway(data.breakaway, j);
        fits[j] = FitFrictionPolygon(means[j], breakaway[j], fit_options, what);
      } else {
        fits[j] = FitFrictionPolygon(means[j], fit_options, what);
      }
    }
    std::vector<std::unique_ptr<AtomicFileWriter>> files;
    files.push_back(std::make_unique<AtomicFileWriter>(o->output));
    WritePolygonYaml(files.back()->stream(), fits, origin + ", " + o->polygon + " polygon");
    if (!o->plots.empty()) {
      std::filesystem::create_directories(o->plots);
      files.push_back(std::make_unique<AtomicFileWriter>(o->plots + "/measurements.csv"));
      WriteFrictionMeasurements(files.back()->stream(), data);
      files.push_back(std::make_unique<AtomicFileWriter>(o->plots + "/means.csv"));
      std::ostream& mm = files.back()->stream();
      mm << "joint,torque,velocity\n";
      for (int j = 0; j < 2; ++j) {
        for (const FrictionSample& s : means[j]) mm << j + 1 << "," << s.torque << "," << s.velocity << "\n";
      }
      files.push_back(std::make_unique<AtomicFileWriter>(o->plots + "/polygon.csv"));
      std::ostream& pc = files.back()->stream();
      pc << "joint,velocity,torque,velocity_std,torque_std\n";
      for (int j = 0; j < 2; ++j) {
        for (int k = 0; k < 6; ++k) {
          pc << j + 1 << "," << fits[j].polygon.velocity[k] << "," << fits[j].polygon.torque[k] << ","
             << fits[j].velocity_std[k] << "," << fits[j].torque_std[k] << "\n";
        }
      }
      files.push_back(std::make_unique<AtomicFileWriter>(o->plots + "/summary.json"));
      std::ostream& js = files.back()->stream();
      js << std::setprecision(8) << "{\n  \"source\": \"" << source << "\",\n  \"polygon\": \"" << o->polygon
         << "\",\n  \"joints\": [\n";
      for (int j = 0; j < 2; ++j) {
        int runs = 0, steady = 0;
        for (const FrictionPoint& p : data.steady) {
          runs += p.joint == j;
          steady += p.joint == j && p.steady;
        }
        js << "    {\"joint\": " << j + 1 << ", \"runs\": " << runs << ", \"steady_runs\": " << steady
           << ", \"levels_fitted\": " << means[j].size() << ", \"rms_residual\": " << fits[j].rms_residual
           << ", \"max_abs_residual\": " << fits[j].max_abs_residual << ", \"iterations\": " << fits[j].iterations
           << ",\n     \"breakaway\": {\"negative\": " << breakaway[j].negative
           << ", \"positive\": " << breakaway[j].positive << ", \"negative_std\": " << breakaway[j].negative_std
           << ", \"positive_std\": " << breakaway[j].positive_std << ", \"runs_moved\": "
           << breakaway[j].negative_count + breakaway[j].positive_count << "},\n     \"velocity\": [";
        for (int k = 0; k < 6; ++k) js << (k ? ", " : "") << fits[j].polygon.velocity[k];
        js << "], \"torque\": [";
        for (int k = 0; k < 6; ++k) js << (k ? ", " : "") << fits[j].polygon.torque[k];
        js << "], \"torque_std\": [";
        for (int k = 0; k < 6; ++k) js << (k ? ", " : "") << fits[j].torque_std[k];
        js << "]}" << (j == 0 ? "," : "") << "\n";
      }
      js << "  ]\n}\n";
    }
    for (auto& f : files) f->Commit();
    for (int j = 0; j < 2; ++j) {
      std::cout << std::setprecision(4) << "joint " << j + 1 << ": " << means[j].size()
                << " torque levels fitted, rms residual " << fits[j].rms_residual << " N m";
      if (o->polygon == "anchored") {
        std::cout << ", breakaway " << -breakaway[j].negative << " / +" << breakaway[j].positive << " N m";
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
  };
  auto o = std::make_shared<Options>();
  CLI::App* in = cmd.add_subcommand(
      "inertia",
      "Base inertial parameters of the arm (incl. reflected rotor inertia) from an exciting trajectory on the "
      "plant, by Ceres least squares; compared with the plant's true values, and their error against angle "
      "noise");
  in->add_option("--params", o->params, "Robot parameter file (YAML); its plant is measured")->capture_default_str();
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
    SCARA_THROW_UNLESS(std::isfinite(o->duration) && o->duration >= 5 && o->duration <= 600,
                       "--duration: must lie in [5, 600] s, got " << o->duration);
    std::vector<double> noise;
    {
      std::stringstream ss(o->noise);
      std::string item;
      while (std::getline(ss, item, ',')) {
        const std::optional<double> v = ParseFiniteNumber(item);
        SCARA_THROW_UNLESS(v && *v >= 0 && *v < 0.1,
                           "--noise: expected comma-separated values in [0, 0.1) rad, got '" << item << "'");
        noise.push_back(*v);
      }
    }
    const RobotFile robot = LoadRobotFile(o->params);
    ExcitationOptions excitation;
    excitation.duration = o->duration;
    const Eigen::Vector4d truth = ArmBaseParameters(robot.plant.model.arm);
    const Eigen::Vector4d nominal = ArmBaseParameters(robot.model.arm);
    const InertiaFitOptions fit_options;
    auto identify = [&](const AngleSensing& sensing) {
      return FitBaseParameters(RecordExcitation(robot, robot.plant, excitation, sensing), robot.model.arm,
                               fit_options, o->params + " excitation");
    };
    const InertiaFit fit = identify(AngleSensing{});  // the encoders as they are
    struct Case {
      std::string sensing;
      double noise;
      InertiaFit fit;
    };
    std::vector<Case> sweep;
    if (!o->plots.empty()) {
      AngleSensing exact;
      exact.quantized = false;
      sweep.push_back({"exact", 0.0, identify(exact)});
      for (double n : noise) {
        AngleSensing s;
        s.angle_noise_std = n;
        sweep.push_back({"encoder", n, identify(s)});
      }
    }
    auto list = [](std::ostream& out, const auto& v) {
      for (int k = 0; k < v.size(); ++k) out << (k ? ", " : "") << v[k];
    };
    std::vector<std::unique_ptr<AtomicFileWriter>> files;
    files.push_back(std::make_unique<AtomicFileWriter>(o->output));
    std::ostream& y = files.back()->stream();
    y << std::setprecision(8)
      << "# Base inertial parameters identified by `scara-balance identify inertia` on the plant of " << o->params
      << "\n# (kg m^2): theta = (I1 + m1 lc1^2 + m2 l1^2 + n1^2 Jr1, I2 + m2 lc2^2, m2 l1 lc2, n2^2 Jr2).\n"
      << "base_parameters: {theta: [";
    list(y, fit.theta);
    y << "], theta_std: [";
    list(y, fit.theta_std);
    y << "]}   # kg m^2, 1 sigma\nfriction: {coulomb: [";
    list(y, fit.coulomb);
    y << "], viscous: [";
    list(y, fit.viscous);
    y << "]}   # N m, N m s/rad, fitted with them\nplant_true_theta: [";
    list(y, truth);
    y << "]   # kg m^2, for comparison\n";
    if (!o->plots.empty()) {
      std::filesystem::create_directories(o->plots);
      files.push_back(std::make_unique<AtomicFileWriter>(o->plots + "/noise_sweep.csv"));
      std::ostream& c = files.back()->stream();
      c << "sensing,noise,theta1,theta2,theta3,theta4,std1,std2,std3,std4,err1,err2,err3,err4\n";
      for (const Case& k : sweep) {
        c << k.sensing << "," << k.noise;
        for (int i = 0; i < 4; ++i) c << "," << k.fit.theta[i];
        for (int i = 0; i < 4; ++i) c << "," << k.fit.theta_std[i];
        for (int i = 0; i < 4; ++i) c << "," << (k.fit.theta[i] - truth[i]) / truth[i];
        c << "\n";
      }
      files.push_back(std::make_unique<AtomicFileWriter>(o->plots + "/summary.json"));
      std::ostream& js = files.back()->stream();
      js << std::setprecision(8) << "{\n  \"params\": \"" << o->params << "\",\n  \"duration\": " << o->duration
         << ",\n  \"true_theta\": [";
      list(js, truth);
      js << "],\n  \"nominal_theta\": [";
      list(js, nominal);
      js << "],\n  \"identified_theta\": [";
      list(js, fit.theta);
      js << "],\n  \"identified_theta_std\": [";
      list(js, fit.theta_std);
      js << "],\n  \"condition_number\": " << fit.condition_number << ",\n  \"rms_residual\": "
         << fit.rms_residual << ",\n  \"samples_used\": " << fit.samples_used << ",\n  \"noise_sweep\": [\n";
      for (std::size_t i = 0; i < sweep.size(); ++i) {
        js << "    {\"sensing\": \"" << sweep[i].sensing << "\", \"noise\": " << sweep[i].noise
           << ", \"worst_relative_error\": "
           << (sweep[i].fit.theta - truth).cwiseQuotient(truth).cwiseAbs().maxCoeff() << "}"
           << (i + 1 < sweep.size() ? "," : "") << "\n";
      }
      js << "  ]\n}\n";
    }
    for (auto& f : files) f->Commit();
    std::cout << std::setprecision(4);
    for (int i = 0; i < 4; ++i) {
      std::cout << "theta_" << i + 1 << " = " << fit.theta[i] << " +- " << fit.theta_std[i] << " kg m^2 (true "
                << truth[i] << ", " << 100 * (fit.theta[i] - truth[i]) / truth[i] << " %)\n";
    }
    for (const Case& k : sweep) {
      std::cout << k.sensing << " angles, noise " << k.noise << " rad: worst error "
                << 100 * (k.fit.theta - truth).cwiseQuotient(truth).cwiseAbs().maxCoeff() << " %\n";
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
