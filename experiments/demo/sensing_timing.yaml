# The demo's reduced version of experiments/sensing_timing.yaml (scripts/demo): fewer grid points, seeds and seconds.
# Sensing and timing: balancing from rest upright for 10 s (the last 2 s give the limit cycle) with the Hall
# quantisation, the sample period and the computation delay swept. The estimator's filters keep their cutoffs
# (10 Hz tilt rate, 80 Hz joint rates; at 5 ms, 200 Hz, 80 Hz is still below Nyquist); at 1 ms the NMPC's
# real-time deadline (control.realtime.mpc_max_solve_time, which must lie inside the period) is 0.5 ms.
question: >-
  How do the Hall sensors' resolution, the sample period and one sample of computation delay set the limit
  cycle and the balance of each controller?
robot: ../../config/scara.yaml
scenario: ../scenarios/tilt_recovery.yaml
duration: 8.0
set: {scenario.initial.tilt: [0.0, 0.0]}
controllers:
  - {label: lqr, controller: lqr}
  - {label: mpc, controller: mpc}
sweep:
  - {key: robot.plant.sensors.tilt.quantization, values: [0.001, 0.003, 0.006]}   # rad
  - zip:
      - {key: robot.control.sample_period, values: [0.002, 0.005]}   # s
      - {key: robot.control.realtime.mpc_max_solve_time, values: [0.001, 0.001]}
  - {key: robot.control.computation_delay, values: [0, 1]}   # samples
seeds: [1]
log_every: 10
case_timeout: 900
metrics: [balanced, fell, limit_cycle_alpha, limit_cycle_beta, rms_tilt, rms_pivot_error, final_pivot_error,
          rms_torque_1, rms_torque_2, fallback_samples]
report:
  - {plot: lines, x: robot.plant.sensors.tilt.quantization, metric: limit_cycle_alpha,
     title: "Limit-cycle amplitude of alpha against the Hall step"}
  - {plot: heatmap, x: robot.plant.sensors.tilt.quantization, y: robot.control.sample_period, metric: balanced,
     title: "Fraction of cases balanced (both delays)"}
  - {plot: heatmap, x: robot.plant.sensors.tilt.quantization, y: robot.control.sample_period,
     metric: limit_cycle_alpha, title: "Limit-cycle amplitude of alpha (mean over seeds and delays)"}
  - {plot: phase_plane, title: "Phase plane (the grid's centre)"}
