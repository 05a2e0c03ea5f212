# A small campaign for the command line's tests (tests/cli_test.sh): two tilts, two seeds, the LQR, 0.5 s.
question: Does the LQR bring 0.05 and 0.45 rad back?
robot: ../../config/scara.yaml
scenario: ../../experiments/scenarios/tilt_recovery.yaml
duration: 0.5
set: {}
controllers:
  - {label: lqr, controller: lqr}
sweep:
  - {key: "scenario.initial.tilt[0]", values: [0.05, 0.45]}
seeds: [1, 2]
log_every: 25
case_timeout: 60
metrics: [balanced, fell, max_tilt, final_pivot_error]
report:
  - {plot: lines, x: "scenario.initial.tilt[0]", metric: fell, title: "Fallen"}
  - {plot: responses, title: "Time responses"}
  - {plot: workspace, title: "Pivot paths"}
