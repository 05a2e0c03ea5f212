# The demo's reduced version of experiments/region_of_attraction_rate.yaml (scripts/demo): fewer grid points, seeds and seconds.
# Region of attraction in the phase plane of one projection: the pendulum released upright in beta with a tilt
# alpha and a tilt rate dalpha, pivot at (0.45, 0.30) m, full plant.
question: >-
  Which initial (alpha, dalpha) does each controller recover: how much tilt rate can each absorb at each tilt?
robot: ../../config/scara.yaml
scenario: ../scenarios/tilt_recovery.yaml
duration: 5.0
set: {"scenario.initial.tilt[1]": 0.0}
controllers:
  - {label: lqr, controller: lqr}
  - {label: mpc, controller: mpc}
sweep:
  - {key: "scenario.initial.tilt[0]", linspace: [-0.4, 0.4, 5]}        # rad, alpha
  - {key: "scenario.initial.tilt_rate[0]", linspace: [-2.0, 2.0, 5]}   # rad/s, dalpha
seeds: [1]
log_every: 10
case_timeout: 600
metrics: [balanced, fell, fall_time, pivot_settling_time, final_pivot_error, max_tilt, max_workspace_violation,
          fallback_samples, solve_time_p99]
report:
  - {plot: heatmap, x: "scenario.initial.tilt[0]", y: "scenario.initial.tilt_rate[0]", metric: balanced,
     title: "Region of attraction in (alpha, dalpha): fraction of seeds balanced"}
  - {plot: heatmap, x: "scenario.initial.tilt[0]", y: "scenario.initial.tilt_rate[0]", metric: fell,
     title: "Fraction of seeds fallen"}
  - {plot: phase_plane, title: "Phase plane at the grid's centre"}
