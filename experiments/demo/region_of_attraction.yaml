# The demo's reduced version of experiments/region_of_attraction.yaml (scripts/demo): fewer grid points, seeds and seconds.
# Region of attraction over the initial tilt: the pendulum released at rest at (alpha, beta), the pivot at the
# paper's set point (0.45, 0.30) m, on the full plant (friction, elasticity, noise, 0.003 rad Hall steps).
question: >-
  Which initial tilts (alpha, beta) does each controller bring back upright with the pivot at its set point,
  and where does the NMPC's region of attraction differ from the LQR's?
robot: ../../config/scara.yaml
scenario: ../scenarios/tilt_recovery.yaml
duration: 5.0                          # s: long enough for the pivot to settle after the largest recoveries
set: {}
controllers:
  - {label: lqr, controller: lqr}
  - {label: mpc, controller: mpc}      # synchronous, control.mpc as in the robot file
sweep:
  - {key: "scenario.initial.tilt[0]", linspace: [-0.4, 0.4, 5]}   # rad, alpha (world frame)
  - {key: "scenario.initial.tilt[1]", linspace: [-0.4, 0.4, 5]}   # rad, beta
seeds: [1]
log_every: 10                          # samples: a 50 Hz log per case
case_timeout: 600                      # s of wall clock
metrics: [balanced, fell, fall_time, pivot_settling_time, final_pivot_error, max_tilt, max_workspace_violation,
          peak_torque_1, peak_torque_2, fallback_samples, solves_at_max_iterations, solve_time_p99]
report:
  - {plot: heatmap, x: "scenario.initial.tilt[0]", y: "scenario.initial.tilt[1]", metric: balanced,
     title: "Region of attraction: fraction of seeds balanced"}
  - {plot: heatmap, x: "scenario.initial.tilt[0]", y: "scenario.initial.tilt[1]", metric: fell,
     title: "Fraction of seeds fallen"}
  - {plot: heatmap, x: "scenario.initial.tilt[0]", y: "scenario.initial.tilt[1]", metric: max_workspace_violation,
     title: "Largest workspace violation (mean over seeds)"}
  - {plot: workspace, title: "Pivot paths"}
  - {plot: responses, title: "Time responses at the grid's centre"}
  - {plot: solve_times, title: "NMPC solve times"}
