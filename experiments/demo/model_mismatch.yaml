# The demo's reduced version of experiments/model_mismatch.yaml (scripts/demo): fewer grid points, seeds and seconds.
# Model mismatch of the pendulum: the plant's pendulum longer or shorter and heavier or lighter than the
# controllers' model (scenario mismatch factors), recovery from the paper's tilt (0.05, -0.04) rad; full plant.
question: >-
  How far may the real pendulum's length and mass be from the model before each controller loses it or its
  pivot error grows?
robot: ../../config/scara.yaml
scenario: ../scenarios/tilt_recovery.yaml
duration: 6.0
set: {}
controllers:
  - {label: lqr, controller: lqr}
  - {label: mpc, controller: mpc}
sweep:
  - {key: scenario.mismatch.pendulum_length, values: [0.7, 1.0, 1.3]}
  - {key: scenario.mismatch.pendulum_mass, values: [0.7, 1.0, 1.3]}
seeds: [1]
log_every: 10
case_timeout: 600
metrics: [balanced, fell, pivot_settling_time, final_pivot_error, rms_pivot_error, rms_tilt, limit_cycle_alpha,
          limit_cycle_beta, max_tilt, fallback_samples]
report:
  - {plot: heatmap, x: scenario.mismatch.pendulum_length, y: scenario.mismatch.pendulum_mass, metric: balanced,
     title: "Fraction of seeds balanced"}
  - {plot: heatmap, x: scenario.mismatch.pendulum_length, y: scenario.mismatch.pendulum_mass, metric: rms_pivot_error,
     title: "RMS pivot error (mean over seeds)"}
  - {plot: responses, title: "Time responses at the nominal pendulum"}
