# Pushes: a horizontal impulse on the pendulum's tip along +x (0.05 s) while it balances at rest, of growing
# size until each controller loses the pendulum; full plant. 0.2 N for 0.05 s gives about 0.4 rad/s of tilt rate.
# Full campaign: 12 forces x 5 seeds x 2 controllers = 120 cases.
question: How large a push on the tip does each controller absorb before it loses the pendulum?
robot: ../config/scara.yaml
scenario: scenarios/push.yaml
duration: 8.0
set: {"scenario.disturbances[0].push.force[1]": 0.0}
controllers:
  - {label: lqr, controller: lqr}
  - {label: mpc, controller: mpc}
sweep:
  - {key: "scenario.disturbances[0].push.force[0]", linspace: [0.1, 1.2, 12]}   # N at the tip, world x
seeds: [1, 2, 3, 4, 5]
log_every: 10
case_timeout: 600
metrics: [balanced, fell, fall_time, max_tilt, pivot_settling_time, final_pivot_error, max_workspace_violation,
          peak_torque_1, peak_torque_2, fallback_samples, solve_time_p99]
report:
  - {plot: lines, x: "scenario.disturbances[0].push.force[0]", metric: balanced,
     title: "Fraction of seeds balanced against the push"}
  - {plot: lines, x: "scenario.disturbances[0].push.force[0]", metric: max_tilt, title: "Largest tilt against the push"}
  - {plot: responses, title: "Time responses (the middle push)"}
  - {plot: workspace, title: "Pivot paths"}
