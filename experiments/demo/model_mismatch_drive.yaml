# The demo's reduced version of experiments/model_mismatch_drive.yaml (scripts/demo): fewer grid points, seeds and seconds.
# Model mismatch of the drives: the plant's friction law scaled against the unchanged friction compensation
# (the polygon of control.friction_compensation), and its rotor inertias scaled; recovery from the paper's tilt.
question: >-
  How much may the real friction and rotor inertia differ from what the compensation and the model assume?
robot: ../../config/scara.yaml
scenario: ../scenarios/tilt_recovery.yaml
duration: 6.0
set: {}
controllers:
  - {label: lqr, controller: lqr}
  - {label: mpc, controller: mpc}
sweep:
  - {key: scenario.mismatch.friction, values: [0.5, 1.0, 1.5]}
  - {key: scenario.mismatch.rotor_inertia, values: [1.0, 2.0]}
seeds: [1]
log_every: 10
case_timeout: 600
metrics: [balanced, fell, pivot_settling_time, final_pivot_error, rms_pivot_error, limit_cycle_alpha,
          limit_cycle_beta, rms_torque_1, rms_torque_2, fallback_samples]
report:
  - {plot: heatmap, x: scenario.mismatch.friction, y: scenario.mismatch.rotor_inertia, metric: balanced,
     title: "Fraction of seeds balanced"}
  - {plot: heatmap, x: scenario.mismatch.friction, y: scenario.mismatch.rotor_inertia, metric: limit_cycle_alpha,
     title: "Limit-cycle amplitude of alpha (mean over seeds)"}
  - {plot: lines, x: scenario.mismatch.friction, metric: rms_pivot_error, title: "RMS pivot error against the friction factor"}
