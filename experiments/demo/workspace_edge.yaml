# The demo's reduced version of experiments/workspace_edge.yaml (scripts/demo): fewer grid points, seeds and seconds.
# The workspace edge: a set point d = 0.70 - x from the box's x_max (0.70 m), y = 0.10 m, the pendulum leaning
# toward the edge by beta (beta > 0 leans toward +x), pivot starting at the set point; full plant.
question: >-
  How close to the workspace edge can each controller work: at which distance from x_max, for which lean toward
  the edge, does its pivot leave the box, and does it still balance?
robot: ../../config/scara.yaml
scenario: ../scenarios/edge_setpoint.yaml
duration: 4.0
set: {}
controllers:
  - {label: lqr, controller: lqr}
  - {label: mpc, controller: mpc}      # the workspace box is a hard constraint of its problem
sweep:
  - zip:                               # the set point and the start together: x = 0.70 - d, d 2..15 cm
      - {key: "scenario.setpoint[0]", values: [0.66, 0.62, 0.58]}
      - {key: "scenario.initial.pivot[0]", values: [0.66, 0.62, 0.58]}
  - {key: "scenario.initial.tilt[1]", values: [0.03, 0.08]}   # rad, lean toward the edge
seeds: [1, 2]
log_every: 10
case_timeout: 600
metrics: [balanced, fell, max_workspace_violation, final_pivot_error, rms_pivot_error, max_tilt, peak_torque_1,
          peak_torque_2, fallback_samples, solves_at_max_iterations, solve_time_p99]
report:
  - {plot: heatmap, x: "scenario.setpoint[0]", y: "scenario.initial.tilt[1]", metric: max_workspace_violation,
     title: "Largest workspace violation (mean over seeds)"}
  - {plot: heatmap, x: "scenario.setpoint[0]", y: "scenario.initial.tilt[1]", metric: balanced,
     title: "Fraction of seeds balanced"}
  - {plot: lines, x: "scenario.setpoint[0]", metric: max_workspace_violation, title: "Violation against the set point"}
  - {plot: workspace, title: "Pivot paths"}
  - {plot: solve_times, title: "NMPC solve times at the edge"}
