// Every command's result as JSON, written in one place: the closed-loop run's summary.json, the NMPC's solve
// statistics, the LQR design, the identification and experiment summaries. nlohmann::ordered_json keeps the
// fields in the order written here (docs/control.md "Command line" lists the summary's).
#pragma once

#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "scara/control/lqr_controller.h"
#include "scara/control/solver_statistics.h"
#include "scara/ident/friction_identification.h"
#include "scara/ident/inertia_identification.h"
#include "scara/runtime/closed_loop.h"
#include "scara/ident/compensation_experiment.h"
#include "scara/runtime/experiments.h"
#include "scara/runtime/robot_run.h"
#include "scara/runtime/robot_server.h"

namespace scara {

using Json = nlohmann::ordered_json;

// An Eigen matrix as an array of rows (a vector as a column: [[v0], [v1], ...]).
Json MatrixJson(const Eigen::Ref<const Eigen::MatrixXd>& m);
// An Eigen vector as a flat array.
Json VectorJson(const Eigen::Ref<const Eigen::VectorXd>& v);

Json ToJson(const BalanceCriterion& c);
// summary.json of `scara-balance run`.
Json ToJson(const RunSummary& s);
// The rejected datagrams by cause (every cause, zeros included) and their total.
Json ToJson(const link::RejectCounts& r);
// summary.json of `scara-balance run --robot`.
Json ToJson(const RobotRunSummary& s);
// summary.json of `scara-balance robot-server`.
Json ToJson(const RobotServerSummary& s);
// The solves' distribution; times also as a multiple of the sample period (s).
Json ToJson(const MpcStatistics& s, double sample_period);
// The NMPC's statistics of a run: ToJson(MpcStatistics) with its mode, fallback samples and plan ages.
Json ToJson(const MpcRunStatistics& s);
// `scara-balance lqr`: both planes (the same design, each with its state names).
Json ToJson(const LqrDesign& d);
// identify friction --plots DIR: DIR/summary.json.
Json ToJson(const FrictionIdentification& id);
// identify inertia --plots DIR: DIR/summary.json.
Json ToJson(const InertiaIdentification& id);
// experiment compensation: DIR/summary.json.
Json ToJson(const CompensationComparison& c);
// experiment max-tilt: DIR/max_tilt.json.
Json ToJson(const LargestTilt& t);

// `j` indented by two spaces, with a final newline (bytes that are not UTF-8 replaced by U+FFFD).
void WriteJson(std::ostream& out, const Json& j);

}  // namespace scara
