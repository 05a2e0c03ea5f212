#include "scara/report/json.h"

#include <cmath>
#include <sstream>
#include <string>

namespace scara {

Json MatrixJson(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  Json rows = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    Json row = Json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(std::move(row));
  }
  return rows;
}

Json VectorJson(const Eigen::Ref<const Eigen::VectorXd>& v) {
  Json out = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v[i]);
  return out;
}

namespace {
Json Quantiles(double median, double p99, double max) {
  return Json{{"median", median}, {"p99", p99}, {"max", max}};
}
}  // namespace

Json ToJson(const BalanceCriterion& c) {
  return Json{{"window_s", c.window},
              {"max_tilt", c.max_tilt},
              {"max_pivot_error", c.max_pivot_error},
              {"transient_s", c.transient},
              {"limit_cycle_window_s", c.limit_cycle_window}};
}

namespace {
Json EventsJson(const std::vector<Event>& events) {
  Json out = Json::array();
  for (const Event& e : events) {
    Json ej{{"t", e.t}, {"type", ToString(e.type)}};
    for (const auto& [k, v] : e.values) ej[k] = v;
    out.push_back(std::move(ej));
  }
  return out;
}
}  // namespace

Json ToJson(const RunSummary& s) {
  Json j;
  j["controller"] = s.controller;
  j["scenario"] = s.scenario;
  j["duration"] = s.duration;
  j["balanced"] = s.balanced;
  j["fell"] = s.fell;
  j["fall_time"] = s.fall_time >= 0 ? Json(s.fall_time) : Json(nullptr);
  j["max_tilt"] = s.max_tilt;
  j["rms_tilt"] = s.rms_tilt;
  j["limit_cycle_amplitude"] = VectorJson(s.limit_cycle_amplitude);
  j["final_pivot_error"] = s.final_pivot_error;
  j["rms_pivot_error"] = s.rms_pivot_error;
  j["pivot_settling_time"] = s.pivot_settling_time >= 0 ? Json(s.pivot_settling_time) : Json(nullptr);
  j["max_workspace_violation"] = s.max_workspace_violation;
  j["max_torque"] = s.max_torque;
  j["peak_torque"] = VectorJson(s.peak_torque);
  j["rms_torque"] = VectorJson(s.rms_torque);
  j["saturated_samples"] = s.saturated_samples;
  j["compute_time_s"] = Quantiles(s.compute_median, s.compute_p99, s.compute_max);
  j["real_time"] = s.real_time;
  if (s.real_time) {
    j["overruns"] = s.overruns;
    j["max_lateness"] = s.max_lateness;
  }
  if (s.safe_stop_armed) {
    j["safe_stop"] = {{"stop_reason", ToString(s.stop_reason)},
                      {"stop_time", s.stop_time >= 0 ? Json(s.stop_time) : Json(nullptr)}};
  }
  if (s.solver_statistics) j["controller_statistics"] = ToJson(*s.solver_statistics);
  j["balance_criterion"] = ToJson(s.criterion);
  j["events"] = EventsJson(s.events);
  return j;
}

Json ToJson(const link::RejectCounts& r) {
  Json j;
  for (const auto& [cause, name] : EnumNames<link::Reject>::kNames) {
    if (cause != link::Reject::kNone) j[name] = r[cause];
  }
  j["total"] = r.total();
  return j;
}

Json ToJson(const RobotRunSummary& s) {
  Json j;
  j["controller"] = s.controller;
  j["robot"] = s.robot;
  j["sample_period"] = s.sample_period;
  j["duration"] = s.duration;
  j["stop_reason"] = ToString(s.stop_reason);
  j["stop_time"] = s.stop_time;
  j["message"] = s.message;
  j["exit_code"] = ExitCode(s.stop_reason);
  j["drives_off_confirmed"] = s.drives_off_confirmed;
  j["balanced"] = s.balanced;
  j["max_tilt_estimate"] = s.max_tilt;
  j["final_pivot_error_estimate"] = s.final_pivot_error;
  j["max_torque"] = s.max_torque;
  Json laws;
  for (const auto& [law, name] : EnumNames<ControlLaw>::kNames) {
    if (law != ControlLaw::kUnset) laws[name] = s.law_samples[static_cast<std::size_t>(law)];
  }
  laws["braking"] = s.braking_samples;
  j["samples_by_law"] = std::move(laws);
  const CycleStatistics& c = s.cycle;
  Json cycle;
  cycle["samples"] = c.samples;
  cycle["latency_s"] = {{"median", c.latency_median}, {"p99", c.latency_p99}, {"p999", c.latency_p999},
                        {"max", c.latency_max}};
  cycle["latency_over_sample_period"] = {{"median", c.latency_median / s.sample_period},
                                         {"p99", c.latency_p99 / s.sample_period},
                                         {"p999", c.latency_p999 / s.sample_period},
                                         {"max", c.latency_max / s.sample_period}};
  cycle["answered_late"] = c.answered_late;
  cycle["answered_over_period"] = c.answered_over_period;
  cycle["states_missed"] = c.states_missed;
  cycle["longest_late_or_missing_run"] = c.longest_late_run;
  cycle["states_lost"] = c.link.states_missed;
  cycle["states_superseded"] = c.link.states_superseded;
  cycle["commands_sent"] = c.link.commands_sent;
  cycle["send_failures"] = c.link.send_failures;
  cycle["states_rejected"] = ToJson(c.link.rejects);
  j["cycle"] = std::move(cycle);
  j["realtime"] = {{"memory_locked", s.realtime.memory_locked}, {"sched_fifo", s.realtime.fifo},
                   {"priority", s.realtime.priority}, {"cpu", s.realtime.cpu},
                   {"warnings", s.realtime.warnings}};
  if (s.solver_statistics) j["controller_statistics"] = ToJson(*s.solver_statistics);
  j["balance_criterion"] = ToJson(s.criterion);
  return j;
}

Json ToJson(const RobotServerSummary& s) {
  Json j;
  j["scenario"] = s.scenario;
  j["sample_period"] = s.sample_period;
  j["samples"] = s.samples;
  j["late_samples"] = s.late_samples;
  j["overdue_states"] = s.overdue_states;
  j["max_lateness"] = s.max_lateness;
  j["commands_accepted"] = s.commands_accepted;
  j["commands_rejected"] = ToJson(s.rejects);
  j["safe_torque_off_trips"] = {{"timeout", s.timeout_trips}, {"missed_samples", s.missed_sample_trips},
                                {"limit", s.limit_trips}};
  j["first_stop_time"] = s.first_stop_time >= 0 ? Json(s.first_stop_time) : Json(nullptr);
  j["first_stop_cause"] = s.first_stop_cause;
  j["last_command_time"] = s.last_command_time >= 0 ? Json(s.last_command_time) : Json(nullptr);
  j["release_time"] = s.release_time >= 0 ? Json(s.release_time) : Json(nullptr);
  j["peer_changes"] = s.peer_changes;
  j["rearms"] = s.rearms;
  j["rearms_refused"] = s.rearms_refused;
  j["fell"] = s.fell;
  j["max_tilt"] = s.max_tilt;
  j["max_abs_torque"] = s.max_abs_torque;
  j["max_workspace_violation"] = s.max_workspace_violation;
  const FrictionLawParams& f = s.friction_law;
  j["friction_law"] = {{"enabled", f.enabled},
                       {"coulomb", VectorJson(f.coulomb)},
                       {"viscous", VectorJson(f.viscous)},
                       {"stribeck_torque", VectorJson(f.stribeck_torque)},
                       {"stribeck_velocity", VectorJson(f.stribeck_velocity)},
                       {"ripple_amplitude", VectorJson(f.ripple_amplitude)},
                       {"ripple_period", VectorJson(f.ripple_period)}};
  auto faults = [](const LinkFaults::Counts& c) {
    return Json{{"datagrams", c.datagrams}, {"lost", c.lost}, {"lost_in_bursts", c.lost_in_bursts},
                {"duplicated", c.duplicated}, {"corrupted", c.corrupted}, {"delayed", c.delayed},
                {"reordered", c.reordered}};
  };
  j["injected_faults"] = {{"to_robot", faults(s.faults_to_robot)},
                          {"to_controller", faults(s.faults_to_controller)},
                          {"sensor_samples", s.faulted_sensor_samples},
                          {"delay_queue_overflows", s.fault_queue_overflows}};
  j["events"] = EventsJson(s.events);
  return j;
}

Json ToJson(const MpcStatistics& s, double T) {
  Json j;
  j["solves"] = s.solves;
  j["applied"] = s.applied;
  j["fallbacks"] = s.fallbacks;
  j["warm_started"] = s.warm;
  j["deadline_misses"] = s.deadline_misses;
  j["failures"] = s.failures;
  j["acceptable"] = s.acceptable;
  j["max_iterations"] = s.max_iterations;
  j["solve_time_s"] = Json{{"median", s.time_median},
                           {"p90", s.time_p90},
                           {"p99", s.time_p99},
                           {"p99.9", s.time_p999},
                           {"max", s.time_max}};
  j["solve_time_over_sample_period"] = Quantiles(s.time_median / T, s.time_p99 / T, s.time_max / T);
  // Iteration counts are whole numbers (nearest-rank quantiles of counts).
  j["iterations"] = Json{{"median", std::lround(s.iterations_median)},
                         {"p99", std::lround(s.iterations_p99)},
                         {"max", std::lround(s.iterations_max)}};
  j["callback_share_median"] = s.callback_share_median;
  return j;
}

Json ToJson(const MpcRunStatistics& s) {
  Json j = ToJson(s.solves, s.sample_period);
  j["mode"] = ToString(s.mode);
  j["fallback_samples"] = s.fallback_samples;
  if (s.mode != MpcParams::Mode::kSynchronous) {
    j["plan_age_s"] = Quantiles(s.plan_age.median, s.plan_age.p99, s.plan_age.max);
  }
  return j;
}

Json ToJson(const LqrDesign& d) {
  Json planes = Json::array();
  const char* names[2] = {"yz", "xz"};
  const Json states[2] = {Json{"alpha", "dalpha", "y", "dy"}, Json{"beta", "dbeta", "x", "dx"}};
  for (int i = 0; i < 2; ++i) {
    planes.push_back(Json{{"plane", names[i]},
                          {"states", states[i]},
                          {"A", MatrixJson(d.A)},
                          {"B", MatrixJson(d.B)},
                          {"Q", MatrixJson(d.q.asDiagonal().toDenseMatrix())},
                          {"R", MatrixJson(Eigen::MatrixXd::Constant(1, 1, d.r))},
                          {"K", MatrixJson(d.K)},
                          {"closed_loop_pole_moduli", MatrixJson(d.closed_loop_pole_moduli.transpose())}});
  }
  return Json{{"sample_period", d.sample_period},
              {"input", "pivot acceleration along the plane's axis, m/s^2; u = K (X0 - X)"},
              {"planes", std::move(planes)}};
}

Json ToJson(const FrictionIdentification& id) {
  Json joints = Json::array();
  for (int j = 0; j < 2; ++j) {
    int runs = 0, steady = 0;
    for (const FrictionPoint& p : id.data.steady) {
      runs += p.joint == j;
      steady += p.joint == j && p.steady;
    }
    const PolygonFit& f = id.fits[j];
    const BreakawayTorque& b = id.breakaway[j];
    joints.push_back(Json{{"joint", j + 1},
                          {"runs", runs},
                          {"steady_runs", steady},
                          {"levels_fitted", id.means[j].size()},
                          {"rms_residual", f.rms_residual},
                          {"max_abs_residual", f.max_abs_residual},
                          {"iterations", f.iterations},
                          {"breakaway",
                           {{"negative", b.negative},
                            {"positive", b.positive},
                            {"negative_std", b.negative_std},
                            {"positive_std", b.positive_std},
                            {"runs_moved", b.negative_count + b.positive_count}}},
                          {"velocity", Json(f.polygon.velocity)},
                          {"torque", Json(f.polygon.torque)},
                          {"torque_std", Json(f.torque_std)}});
  }
  Json out{{"source", id.source}, {"polygon", ToString(id.polygon)}, {"measured_on", id.data.robot},
           {"plan", id.data.plan}};
  if (id.campaign) {
    const FrictionCampaign& c = *id.campaign;
    Json campaign{{"robot", c.robot},
                  {"runs_planned", c.runs_planned},
                  {"runs_done", c.runs_done},
                  {"expected_duration", c.expected_duration},
                  {"duration", c.duration},
                  {"wall_time", c.wall_time}};
    if (c.stop) {
      campaign["stop"] = Json{{"reason", ToString(c.stop->reason)},
                              {"time", c.stop->time},
                              {"run", c.stop->run},
                              {"message", c.stop->message}};
    }
    out["campaign"] = std::move(campaign);
  }
  out["fitted"] = id.fitted();
  out["joints"] = std::move(joints);
  return out;
}

Json ToJson(const InertiaIdentification& id) {
  Json sweep = Json::array();
  for (const InertiaIdentification::SweepCase& k : id.noise_sweep) {
    sweep.push_back(Json{{"sensing", k.sensing},
                         {"noise", k.noise},
                         {"worst_relative_error", k.WorstRelativeError(id.true_theta)}});
  }
  return Json{{"robot", id.source},
              {"duration", id.duration},
              {"wall_time", id.wall_time},
              {"true_theta", VectorJson(id.true_theta)},
              {"nominal_theta", VectorJson(id.nominal_theta)},
              {"identified_theta", VectorJson(id.fit.theta)},
              {"identified_theta_std", VectorJson(id.fit.theta_std)},
              {"condition_number", id.fit.condition_number},
              {"rms_residual", id.fit.rms_residual},
              {"samples_used", id.fit.samples_used},
              {"noise_sweep", std::move(sweep)}};
}

Json ToJson(const CompensationComparison& c) {
  Json cases = Json::array();
  for (std::size_t i = 0; i < c.cases.size(); ++i) {
    const CompensationResult& r = c.cases[i];
    cases.push_back(Json{{"friction", c.names[i]},
                         {"mean_relative_deviation", VectorJson(r.mean_relative_deviation)},
                         {"rms_deviation", VectorJson(r.rms_deviation)},
                         {"max_tracking_error", VectorJson(r.max_tracking_error)},
                         {"samples_used", r.samples_used},
                         {"samples_left_out", r.samples_left_out}});
  }
  std::ostringstream metric;
  metric << "mean |ddq - ddq_s| / mean |ddq_s| per joint, after " << c.options.settle_time
         << " s; ddq from the encoders and ddq_s smoothed by the same Savitzky-Golay window of "
         << 2 * c.options.acceleration_half_window + 1 << " samples";
  return Json{{"params", c.params},
              {"robot", c.robot},
              {"friction_file", c.friction_file},
              {"duration", c.options.duration},
              {"metric", metric.str()},
              {"cases", std::move(cases)}};
}

Json ToJson(const LargestTilt& t) {
  Json directions = Json::array();
  for (const TiltRecovery& r : t.directions) {
    directions.push_back(Json{{"direction", r.direction},
                              {"largest_recovered_tilt", r.largest_tilt},
                              {"smallest_failed_tilt", r.first_failure}});
  }
  std::ostringstream criterion;
  criterion << "balanced after " << t.duration << " s (" << t.criterion.Describe() << ")";
  return Json{{"controller", t.controller},
              {"criterion", criterion.str()},
              {"balance_criterion", ToJson(t.criterion)},
              {"directions", std::move(directions)}};
}

void WriteJson(std::ostream& out, const Json& j) {
  // Strings that are not UTF-8 (a path in another encoding) get U+FFFD where a byte does not decode, instead
  // of failing the whole file; non-finite numbers are written as null.
  out << j.dump(2, ' ', false, Json::error_handler_t::replace) << "\n";
}

}  // namespace scara
