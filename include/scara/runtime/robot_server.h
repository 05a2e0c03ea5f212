// The robot stand-in (`scara-balance robot-server`): the project's Plant on the wall clock behind the robot
// link, a hardware-in-the-loop robot and the reference implementation of the robot's side of
// docs/robot-protocol.md. Every sample ends at an absolute deadline, t0 + k T on CLOCK_MONOTONIC (the waits
// are ppoll calls on the socket up to it, so that a command wakes the robot at once and no error
// accumulates): the plant is integrated up to the deadline, its sensors are read and the state is sent to the
// peer. A command that arrives in between is applied at its arrival: the plant is integrated up to that
// instant with the torque held so far, then with the new one.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scara/hw/link_faults.h"
#include "scara/hw/robot_side.h"
#include "scara/hw/udp_socket.h"
#include "scara/params/faults.h"
#include "scara/params/params.h"
#include "scara/params/scenario.h"
#include "scara/plant/plant.h"

namespace scara {

struct RobotServerOptions {
  UdpAddress bind = ParseUdpAddress("127.0.0.1:7700", "bind");
  double duration = 60;               // s of robot time after the first command; then the server stops
  double wait_for_controller = 60;    // s: without any valid command in this time the server gives up
  link::RobotSideConfig link;         // sample period, watchdog, torque limits
  std::optional<FaultParams> faults;  // injected on the link and in the sensors (robot-server --faults)
  WorkspaceParams workspace;          // the box the summary's true workspace violation is measured against
  // Called once the socket is bound, with its address (port 0 in `bind`: the one the kernel chose).
  std::function<void(const UdpAddress&)> on_listening;
};

// One sample as the robot saw it.
struct RobotServerLogRow {
  double t = 0;                                           // s, robot clock (0 at the first state)
  State<double> x_true = State<double>::Zero();           // plant truth at the sample
  Eigen::Vector2d q_sensor = Eigen::Vector2d::Zero();     // rad, sent
  Eigen::Vector2d tilt_sensor = Eigen::Vector2d::Zero();  // rad, sent (alpha_E, beta_E)
  Eigen::Vector2d tau_applied = Eigen::Vector2d::Zero();  // N m, during the sample that ends here
  std::uint16_t flags = 0;
  std::uint32_t seq = 0, last_command_seq = 0;
  int commands = 0;     // valid commands that arrived during the sample
  double lateness = 0;  // s, the state went out this long after its deadline
};

struct RobotServerSummary {
  std::string scenario;
  double sample_period = 0;  // s
  long samples = 0;          // samples: states sent, and overdue ones not sent
  long late_samples = 0;     // states sent more than half a sample period after their deadline
  long overdue_states = 0;   // states not sent: more than a sample period late (their seq used up)
  double max_lateness = 0;   // s
  long commands_accepted = 0;
  link::RejectCounts rejects;  // by cause
  long timeout_trips = 0, missed_sample_trips = 0, limit_trips = 0;
  double first_stop_time = -1;    // s, robot clock (-1: no safe torque off)
  std::string first_stop_cause;   // "timeout", "missed_samples", "limit", or empty
  double last_command_time = -1;  // s, arrival of the last valid command
  long peer_changes = 0, rearms = 0, rearms_refused = 0;
  double release_time = -1;   // s, the pendulum let go (first enable)
  bool fell = false;          // the plant halted: pendulum fallen or out of its notch
  double max_tilt = 0;        // rad, after release
  double max_abs_torque = 0;  // N m, max |tau_applied| over the run
  double max_workspace_violation = 0;  // m, the true pivot outside options.workspace, after release
  LinkFaults::Counts faults_to_robot, faults_to_controller;  // what the fault injector did to each direction
  long faulted_sensor_samples = 0;
  long fault_queue_overflows = 0;  // delayed datagrams lost because the delay queue was full
  std::vector<Event> events;
  FrictionLawParams friction_law;  // the law this plant drew (nominal times its seeded variation)
};

struct RobotServerResult {
  std::vector<RobotServerLogRow> log;
  RobotServerSummary summary;
};

// Runs the robot until options.duration has passed since the first state, or `stop` becomes true (a signal
// handler may set it). scara::Error when the port cannot be bound or no controller appears in time.
RobotServerResult RunRobotServer(const PlantParams& plant_params, const Scenario& scenario,
                                 const RobotServerOptions& options, const std::atomic<bool>& stop);

// The server's log.csv: one row per sample.
void WriteRobotServerLogCsv(const std::vector<RobotServerLogRow>& log, std::ostream& out);

}  // namespace scara
