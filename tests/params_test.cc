// The robot file loader: the default file loads to the documented values, and each kind of bad file is
// rejected with an error naming the file, the key and the rule.
#include <gtest/gtest.h>

#include <regex>

#include "scara/common/error.h"
#include "scara/params/params.h"
#include "test_util.h"

namespace scara {
namespace {

using testing::DefaultRobotText;

TEST(Params, DefaultFileLoads) {
  const RobotFile f = LoadRobotFile(testing::DefaultRobotPath());
  EXPECT_DOUBLE_EQ(f.model.arm.link[0].length, 0.45);
  EXPECT_DOUBLE_EQ(f.model.arm.link[1].inertia, 0.045);
  EXPECT_DOUBLE_EQ(f.model.arm.gear_ratio[1], 100);
  EXPECT_DOUBLE_EQ(f.model.arm.joint_min[0], -2.6);
  EXPECT_DOUBLE_EQ(f.model.arm.joint_max[1], 2.6);
  EXPECT_DOUBLE_EQ(f.model.pendulum.inertia, 0.0196);
  EXPECT_DOUBLE_EQ(f.model.gravity, 9.81);
  EXPECT_TRUE(f.plant.friction.enabled);
  EXPECT_DOUBLE_EQ(f.plant.friction.stribeck_velocity[0], 0.05);
  EXPECT_TRUE(f.plant.elasticity.enabled);
  EXPECT_EQ(f.plant.tilt_sensor.type, TiltSensorParams::Type::kHall);
  EXPECT_DOUBLE_EQ(f.plant.tilt_sensor.quantization, 0.003);
  EXPECT_DOUBLE_EQ(f.workspace.reach_max, 0.75);
  // Nominal and true parameters agree unless plant.true_parameters says otherwise.
  EXPECT_DOUBLE_EQ(f.plant.model.pendulum.length, f.model.pendulum.length);
  EXPECT_NEAR(f.model.arm.ReflectedRotorInertia()[0], 0.068, 1e-12);
}

// Replaces the first occurrence of `from` (must exist) in the default file's text.
std::string Edit(const std::string& from, const std::string& to) {
  std::string text = DefaultRobotText();
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "test setup: '" << from << "' is not in the default file";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// Expects the text to be rejected with a message matching every regex in `must_match`.
void ExpectRejected(const std::string& text, const std::vector<std::string>& must_match) {
  try {
    ParseRobotFile(text, "bad.yaml");
    ADD_FAILURE() << "accepted a bad file; expected an error matching " << must_match.front();
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("bad.yaml", 0), 0u) << "the message must start with the file name: " << msg;
    for (const std::string& re : must_match) {
      EXPECT_TRUE(std::regex_search(msg, std::regex(re))) << "'" << msg << "' does not match '" << re << "'";
    }
  }
}

struct BadCase {
  const char* name;
  const char* from;
  const char* to;
  std::vector<std::string> expect;
};

class BadFile : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadFile, IsRejectedNamingKeyAndRule) {
  const BadCase& c = GetParam();
  ExpectRejected(Edit(c.from, c.to), c.expect);
}

const BadCase kBadCases[] = {
    {"missing_key", "mass: 8.0, ", "", {"missing key 'robot\\.link1\\.mass'"}},
    {"missing_section", "pendulum: {mass", "pendulumm: {mass", {"unknown key 'pendulumm'"}},
    {"unknown_key",
     "gear_ratio: [100, 100]",
     "gear_ratio: [100, 100]\n  gear_ration: 3",
     {"unknown key 'robot\\.gear_ration'", "expected one of"}},
    {"wrong_type", "mass: 8.0", "mass: heavy", {"robot\\.link1\\.mass", "expected a number", "'heavy'"}},
    {"not_finite", "mass: 4.0", "mass: .nan", {"robot\\.link2\\.mass", "finite"}},
    {"infinite", "inertia: 0.15", "inertia: .inf", {"robot\\.link1\\.inertia", "finite"}},
    {"negative_mass", "mass: 8.0", "mass: -8.0", {"robot\\.link1\\.mass", "must be > 0", "-8"}},
    {"com_beyond_length", "com: 0.175", "com: 0.5", {"robot\\.link2\\.com", "com <= length"}},
    {"pendulum_inertia_below_mc2",
     "inertia: 0.0196",
     "inertia: 0.01",
     {"pendulum\\.inertia", "mass\\*com\\^2", "parallel-axis"}},
    {"pendulum_com_beyond_length", "com: 0.35", "com: 0.8", {"pendulum\\.com", "com <= length"}},
    {"vector_length", "torque_limit: [40, 20]", "torque_limit: [40]", {"robot\\.torque_limit", "2 numbers"}},
    {"negative_torque_limit",
     "torque_limit: [40, 20]",
     "torque_limit: [40, -20]",
     {"robot\\.torque_limit\\[1\\]", "> 0"}},
    {"gear_ratio_below_one",
     "gear_ratio: [100, 100]",
     "gear_ratio: [0.5, 100]",
     {"robot\\.gear_ratio\\[0\\]", "\\[1, 10000\\]"}},
    {"joint_limits_inverted",
     "[[-2.6, 2.6], [-2.6, 2.6]]",
     "[[2.6, -2.6], [-2.6, 2.6]]",
     {"robot\\.joint_limit\\[0\\]", "lower limit must be below"}},
    {"negative_gravity", "gravity: 9.81", "gravity: -9.81", {"'gravity'", "> 0"}},
    {"reach_beyond_arm",
     "reach: [0.25, 0.75]",
     "reach: [0.25, 0.95]",
     {"workspace\\.reach\\[1\\]", "l1 \\+ l2"}},
    {"box_inverted", "x: [0.0, 0.70]", "x: [0.70, 0.0]", {"workspace\\.box\\.x", "x_min < x_max"}},
    {"negative_coulomb",
     "coulomb: [2.0, 1.2]",
     "coulomb: [-2.0, 1.2]",
     {"plant\\.friction\\.coulomb\\[0\\]", ">= 0"}},
    {"ripple_above_coulomb",
     "ripple_amplitude: [0.3, 0.2]",
     "ripple_amplitude: [3.0, 0.2]",
     {"plant\\.friction\\.ripple_amplitude\\[0\\]", "change sign"}},
    {"zero_stribeck_velocity",
     "stribeck_velocity: [0.05, 0.05]",
     "stribeck_velocity: [0.0, 0.05]",
     {"plant\\.friction\\.stribeck_velocity\\[0\\]", "> 0"}},
    {"variation_too_large",
     "variation: 0.1",
     "variation: 1.5",
     {"plant\\.friction\\.variation", "\\[0, 1\\)"}},
    {"duplicate_key", "mass: 8.0,", "mass: 8.0, mass: -3.0,", {"robot\\.link1\\.mass' is given twice"}},
    {"quoted_number", "mass: 8.0", "mass: \"8.0\"", {"robot\\.link1\\.mass", "quoted string"}},
    {"huge_gear_ratio",
     "gear_ratio: [100, 100]",
     "gear_ratio: [1e200, 100]",
     {"robot\\.gear_ratio\\[0\\]", "10000"}},
    {"box_outside_reach", "x: [0.0, 0.70]", "x: [5.0, 6.0]", {"workspace\\.box", "overlap"}},
    {"too_stiff_for_substep",
     "stiffness: [2.5e4, 1.0e4]",
     "stiffness: [1.0e8, 1.0e4]",
     {"plant\\.elasticity\\.stiffness\\[0\\]", "too stiff for the substep"}},
    {"bad_computation_delay",
     "computation_delay: 0",
     "computation_delay: 2",
     {"control\\.computation_delay", "0 or 1"}},
    {"bad_tilt_rate_method",
     "method: filtered_difference",
     "method: magic",
     {"control\\.estimation\\.tilt_rate\\.method"}},
    {"negative_lqr_weight", "Q: [2000.0,", "Q: [-2000.0,", {"control\\.lqr\\.Q\\[0\\]", "> 0"}},
    {"polygon_not_increasing",
     "velocity: [-2.0, -0.5, -0.03, 0.03, 0.5, 2.0], torque: [-5.0",
     "velocity: [-2.0, -0.5, 0.03, 0.03, 0.5, 2.0], torque: [-5.0",
     {"control\\.friction_compensation\\.joint1\\.velocity", "increase strictly"}},
    {"polygon_wrong_size",
     "torque: [-2.8, -1.6, -1.64, 1.64, 1.6, 2.8]",
     "torque: [-2.8, 1.6, 2.8]",
     {"control\\.friction_compensation\\.joint2\\.torque", "6 torques"}},
    {"substep_too_long", "substep: 1.0e-4", "substep: 1.0e-3", {"plant\\.substep", "1e-4"}},
    {"fall_tilt_beyond_domain", "fall_tilt: 0.5", "fall_tilt: 2.0", {"plant\\.fall_tilt", "pi/2"}},
    {"negative_seed", "seed: 1", "seed: -1", {"plant\\.seed", ">= 0"}},
    {"fractional_seed", "seed: 1", "seed: 1.5", {"plant\\.seed", "whole number"}},
    {"unknown_tilt_type",
     "type: hall",
     "type: laser",
     {"plant\\.sensors\\.tilt\\.type", "'hall' or 'encoder'"}},
    {"negative_noise",
     "noise_std: 5.0e-4",
     "noise_std: -5.0e-4",
     {"plant\\.sensors\\.tilt\\.noise_std", ">= 0"}},
    {"encoder_counts_fraction",
     "counts_per_rev: [4096, 4096]",
     "counts_per_rev: [4096.5, 4096]",
     {"plant\\.sensors\\.joint_encoder\\.counts_per_rev\\[0\\]", "whole number"}},
    {"negative_stiffness",
     "stiffness: [2.5e4, 1.0e4]",
     "stiffness: [-2.5e4, 1.0e4]",
     {"plant\\.elasticity\\.stiffness\\[0\\]", "> 0"}},
    {"true_parameters_bad_word",
     "true_parameters: nominal",
     "true_parameters: same",
     {"plant\\.true_parameters", "'nominal' or a mapping"}},
    {"true_parameters_unknown_key",
     "true_parameters: nominal",
     "true_parameters: {pendulum: {lenght: 0.8}}",
     {"unknown key 'plant\\.true_parameters\\.pendulum\\.lenght'"}},
    {"true_parameters_impossible",
     "true_parameters: nominal",
     "true_parameters: {pendulum: {com: 0.9}}",
     {"plant\\.true_parameters\\.pendulum\\.com", "com <= length"}},
    {"yaml_syntax", "link1: {length: 0.45,", "link1: {length: [0.45,", {"not valid YAML"}},
};

INSTANTIATE_TEST_SUITE_P(AllKinds, BadFile, ::testing::ValuesIn(kBadCases),
                         [](const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; });

TEST(Params, ErrorsGiveTheLine) {
  // "mass: -8.0" is on the line of robot.link1 in the default file.
  const std::string text = Edit("mass: 8.0", "mass: -8.0");
  int line = 1;
  for (char c : text.substr(0, text.find("mass: -8.0"))) line += c == '\n';
  ExpectRejected(text, {"^bad\\.yaml:" + std::to_string(line) + ": "});
}

TEST(Params, TrueParametersOverrideOnlyThePlant) {
  const RobotFile f = ParseRobotFile(Edit("true_parameters: nominal",
                                          "true_parameters: {pendulum: {length: 0.84, "
                                          "com: 0.42, inertia: 0.028224}}"),
                                     "mismatch.yaml");
  EXPECT_DOUBLE_EQ(f.model.pendulum.length, 0.7);
  EXPECT_DOUBLE_EQ(f.plant.model.pendulum.length, 0.84);
  EXPECT_DOUBLE_EQ(f.plant.model.pendulum.mass, 0.12);  // not overridden: nominal
}

TEST(Params, FrictionAndElasticityCanBeSwitchedOff) {
  std::string text = DefaultRobotText();
  const auto b = text.find("  friction:");
  const auto e = text.find("  sensors:");
  text.replace(b, e - b, "  friction: none\n  elasticity: none\n");
  const RobotFile f = ParseRobotFile(text, "rigid.yaml");
  EXPECT_FALSE(f.plant.friction.enabled);
  EXPECT_FALSE(f.plant.elasticity.enabled);
}

TEST(Params, PendulumEncoderInPlaceOfTheHallSensors) {
  std::string text = DefaultRobotText();
  const auto b = text.find("\n    tilt:") + 1;
  text.replace(b, std::string::npos, "    tilt: {type: encoder, counts_per_rev: 4096, offset: [0.0, 0.0]}\n");
  const RobotFile f = ParseRobotFile(text, "encoder.yaml");
  EXPECT_EQ(f.plant.tilt_sensor.type, TiltSensorParams::Type::kEncoder);
  EXPECT_NEAR(f.plant.tilt_sensor.quantization, 2 * M_PI / 4096, 1e-15);
  std::string overflow = text;
  overflow.replace(overflow.find("4096, offset"), 4, "4294967297");
  ExpectRejected(overflow, {"plant\\.sensors\\.tilt\\.counts_per_rev", "2\\^30"});
}

TEST(Params, SafeStopAndRealTimeSections) {
  const RobotFile f = ParseRobotFile(DefaultRobotText(), "scara.yaml");
  ASSERT_TRUE(f.control.safe_stop.max_tilt.has_value());
  EXPECT_DOUBLE_EQ(*f.control.safe_stop.max_tilt, 0.35);
  EXPECT_EQ(f.control.safe_stop.braking_damping, Eigen::Vector2d(20.0, 8.0));
  EXPECT_EQ(f.control.realtime.watchdog_samples, 10);
  EXPECT_DOUBLE_EQ(f.control.realtime.command_timeout, 0.02);
  // Each trigger can be switched off.
  const RobotFile off = ParseRobotFile(Edit("max_tilt: 0.35", "max_tilt: off"), "scara.yaml");
  EXPECT_FALSE(off.control.safe_stop.max_tilt.has_value());
  EXPECT_FALSE(ParseRobotFile(Edit("workspace_margin: 0.03", "workspace_margin: off"), "scara.yaml")
                   .control.safe_stop.workspace_margin.has_value());
  ExpectRejected(Edit("max_tilt: 0.35", "max_tilt: 2.0"), {"control\\.safe_stop\\.max_tilt", "\\(0, 1\\.5\\)"});
  ExpectRejected(Edit("max_tilt: 0.35", "max_tilt: none"), {"control\\.safe_stop\\.max_tilt", "expected a number"});
  ExpectRejected(Edit("joint_limit_margin: 0.05", "joint_limit_margin: -0.05"),
                 {"control\\.safe_stop\\.joint_limit_margin", ">= 0 or 'off'"});
  ExpectRejected(Edit("braking_damping: [20.0, 8.0]", "braking_damping: [20.0, 0.0]"),
                 {"control\\.safe_stop\\.braking_damping\\[1\\]", "> 0"});
  ExpectRejected(Edit("max_braking_time: 1.0", "max_braking_time: 0"), {"control\\.safe_stop\\.max_braking_time"});
  ExpectRejected(Edit("priority: 80", "priority: 100"), {"control\\.realtime\\.priority", "\\[1, 99\\]"});
  ExpectRejected(Edit("loop_cpu: 1", "loop_cpu: -2"), {"control\\.realtime\\.loop_cpu"});
  ExpectRejected(Edit("watchdog_samples: 10", "watchdog_samples: 0"), {"control\\.realtime\\.watchdog_samples"});
  ExpectRejected(Edit("command_timeout: 0.02", "command_timeout: 0.001"),
                 {"control\\.realtime\\.command_timeout", "control\\.sample_period"});
  ExpectRejected(Edit("mpc_max_solve_time: 0.0015", "mpc_max_solve_time: 0.002"),
                 {"control\\.realtime\\.mpc_max_solve_time", "\\(0, control\\.sample_period\\)"});
  ExpectRejected(Edit("mpc_prepare_margin: 0.0001", "mpc_prepare_margin: -0.001"),
                 {"control\\.realtime\\.mpc_prepare_margin", "\\[0, control\\.sample_period\\)"});
  ExpectRejected(Edit("    mpc_prepare_margin: 0.0001", ""), {"missing key 'control\\.realtime\\.mpc_prepare_margin'"});
  ExpectRejected(Edit("    rest_velocity: 0.02", "    rest_velocity: 0.02\n    rest_speed: 1"),
                 {"unknown key 'control\\.safe_stop\\.rest_speed'"});
}

TEST(Params, TheMpcBlockIsCheckedLikeTheRest) {
  const RobotFile f = ParseRobotFile(DefaultRobotText(), "scara.yaml");
  EXPECT_EQ(f.control.mpc.problem.horizon, 10);
  EXPECT_DOUBLE_EQ(f.control.mpc.problem.interval, 0.07);
  EXPECT_DOUBLE_EQ(f.control.mpc.problem.first_interval, 0.03);
  EXPECT_EQ(f.control.mpc.solver.hessian, MpcParams::Hessian::kGaussNewton);
  EXPECT_EQ(f.control.mpc.problem.workspace_penalty, 300.0);          // per m
  EXPECT_EQ(f.control.mpc.problem.workspace_penalty_width, 0.005);    // m, smooth
  EXPECT_EQ(ParseRobotFile(Edit("workspace_penalty_width: 0.005", "workspace_penalty_width: 0"), "scara.yaml")
                .control.mpc.problem.workspace_penalty_width,
            0.0);  // the exact L1 penalty on slacks
  ExpectRejected(Edit("    workspace_penalty_width: 0.005", ""),
                 {"missing key 'control\\.mpc\\.workspace_penalty_width'"});
  ExpectRejected(Edit("workspace_penalty_width: 0.005", "workspace_penalty_width: -0.001"),
                 {"control\\.mpc\\.workspace_penalty_width", "must lie in \\[0, 0\\.1\\] m"});
  ExpectRejected(Edit("workspace_penalty: 300.0", "workspace_penalty: hard"),
                 {"control\\.mpc\\.workspace_penalty_width", "0 with workspace_penalty 'hard'"});
  EXPECT_TRUE(f.control.mpc.solver.warm_start);
  ExpectRejected(Edit("hessian: gauss_newton", "hessian: newton"),
                 {"control\\.mpc\\.hessian", "expected 'gauss_newton', 'exact' or 'lbfgs'"});
  EXPECT_EQ(ParseRobotFile(Edit("hessian: gauss_newton", "hessian: exact"), "scara.yaml").control.mpc.solver.hessian,
            MpcParams::Hessian::kExact);
  EXPECT_EQ(f.control.mpc.solver.linear_solver, MpcParams::LinearSolver::kLdl);
  EXPECT_EQ(ParseRobotFile(Edit("linear_solver: ldl", "linear_solver: mumps"), "scara.yaml").control.mpc.solver.linear_solver,
            MpcParams::LinearSolver::kMumps);
  ExpectRejected(Edit("linear_solver: ldl", "linear_solver: ma27"),
                 {"control\\.mpc\\.linear_solver", "expected 'mumps' or 'ldl'"});
  ExpectRejected(Edit("    linear_solver: ldl", ""), {"missing key 'control\\.mpc\\.linear_solver'"});
  EXPECT_EQ(f.control.mpc.schedule.local_feedback, MpcParams::LocalFeedback::kPlan);
  EXPECT_EQ(ParseRobotFile(Edit("local_feedback: plan", "local_feedback: none"), "scara.yaml")
                .control.mpc.schedule.local_feedback,
            MpcParams::LocalFeedback::kNone);
  ExpectRejected(
      Edit("local_feedback: plan", "local_feedback: lqr"),
      {"control\\.mpc\\.local_feedback", "expected 'plan', 'plan_constrained', 'equilibrium' or 'none'"});
  ExpectRejected(Edit("    local_feedback: plan", ""), {"missing key 'control\\.mpc\\.local_feedback'"});
  ExpectRejected(Edit("    prepare_next_solve: true", ""), {"missing key 'control\\.mpc\\.prepare_next_solve'"});
  EXPECT_EQ(f.control.mpc.schedule.stopped_solve, MpcParams::StoppedSolve::kIterate);
  EXPECT_EQ(ParseRobotFile(Edit("stopped_solve: iterate", "stopped_solve: plan"), "scara.yaml")
                .control.mpc.schedule.stopped_solve,
            MpcParams::StoppedSolve::kPlan);
  ExpectRejected(Edit("stopped_solve: iterate", "stopped_solve: lqr"),
                 {"control\\.mpc\\.stopped_solve", "expected 'iterate' or 'plan'"});
  ExpectRejected(Edit("    stopped_solve: iterate", ""), {"missing key 'control\\.mpc\\.stopped_solve'"});
  ExpectRejected(Edit("prepare_next_solve: true", "prepare_next_solve: 2"), {"control\\.mpc\\.prepare_next_solve"});
  EXPECT_TRUE(f.control.mpc.schedule.delay_compensation);
  ExpectRejected(Edit("delay_compensation: true", "delay_compensation: 1"),
                 {"control\\.mpc\\.delay_compensation", "true or false"});
  ExpectRejected(Edit("    delay_compensation: true", ""),
                 {"missing key 'control\\.mpc\\.delay_compensation'"});
  ExpectRejected(Edit("horizon: 10", "horizon: 1"), {"control\\.mpc\\.horizon", "must lie in \\[2, 200\\]"});
  ExpectRejected(Edit("warm_start: true", "warm_start: yes"), {"control\\.mpc\\.warm_start", "true or false"});
  EXPECT_TRUE(f.control.mpc.solver.warm_start_feedback);
  ExpectRejected(Edit("warm_start_feedback: true", "warm_start_feedback: yes"),
                 {"control\\.mpc\\.warm_start_feedback", "true or false"});
  ExpectRejected(Edit("    warm_start_feedback: true", ""), {"missing key 'control\\.mpc\\.warm_start_feedback'"});
  EXPECT_FALSE(f.control.mpc.solver.advanced_step);
  ExpectRejected(Edit("advanced_step: false", "advanced_step: no"),
                 {"control\\.mpc\\.advanced_step", "true or false"});
  ExpectRejected(Edit("    advanced_step: false", ""), {"missing key 'control\\.mpc\\.advanced_step'"});
  ExpectRejected(Edit("    interval: 0.07", "    interval: 0.001"), {"control\\.mpc\\.interval"});
  ExpectRejected(Edit("first_interval: 0.03", "first_interval: 0.08"),
                 {"control\\.mpc\\.first_interval", "\\[control\\.sample_period, control\\.mpc\\.interval\\]"});
  ExpectRejected(Edit("first_interval: 0.03", "first_interval: 0.001"), {"control\\.mpc\\.first_interval"});
  ExpectRejected(Edit("    first_interval: 0.03", "    "), {"control\\.mpc\\.first_interval"});
  EXPECT_DOUBLE_EQ(
      ParseRobotFile(Edit("first_interval: 0.03", "first_interval: 0"), "scara.yaml").control.mpc.problem.first_interval,
      0.0);  // the regular interval
  ExpectRejected(Edit("solver_period: 0.01", "solver_period: 0.1"), {"control\\.mpc\\.solver_period"});
  ExpectRejected(Edit("    tolerance: 1.0e-4", ""), {"missing key 'control\\.mpc\\.tolerance'"});
  ExpectRejected(Edit("max_plan_age: 0.05", "max_plan_age: 0.015"),
                 {"control\\.mpc\\.max_plan_age", "2 control\\.mpc\\.solver_period"});
  EXPECT_EQ(ParseRobotFile(Edit("mode: synchronous", "mode: threaded"), "scara.yaml").control.mpc.schedule.mode,
            MpcParams::Mode::kThreaded);
  ExpectRejected(Edit("mode: synchronous", "mode: parallel"),
                 {"control\\.mpc\\.mode", "'synchronous', 'pipelined', 'asynchronous' or 'threaded'"});
}

TEST(Params, FrictionMustBeNoneOrALaw) {
  std::string text = DefaultRobotText();
  const auto b = text.find("  friction:");
  const auto e = text.find("  elasticity:");
  text.replace(b, e - b, "  friction: nothing\n");
  ExpectRejected(text, {"key 'plant\\.friction'", "expected a mapping"});
}

TEST(Params, UnreadableFileIsNamed) {
  try {
    LoadRobotFile("/nonexistent/robot.yaml");
    ADD_FAILURE() << "accepted a missing file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.yaml"), std::string::npos) << e.what();
  }
}

TEST(Params, HandBuiltParametersAreValidatedToo) {
  ModelParams m = testing::DefaultRobot().model;
  m.pendulum.inertia = 0.5 * m.pendulum.mass * m.pendulum.com * m.pendulum.com;
  EXPECT_THROW(Validate(m, "test"), Error);
  PlantParams p = testing::DefaultRobot().plant;
  p.substep = 2e-4;
  EXPECT_THROW(Validate(p, "test"), Error);
  EXPECT_NO_THROW(Validate(testing::DefaultRobot().plant.Ideal(), "test"));
}

TEST(Params, IdealSwitchesEverythingOff) {
  const PlantParams p = testing::DefaultRobot().plant.Ideal();
  EXPECT_FALSE(p.friction.enabled);
  EXPECT_FALSE(p.elasticity.enabled);
  EXPECT_EQ(p.tilt_sensor.quantization, 0);
  EXPECT_EQ(p.tilt_sensor.noise_std, 0);
  EXPECT_TRUE(p.tilt_sensor.offset.isZero());
}

}  // namespace
}  // namespace scara
