# The NMPC's design: horizon length and interval, Hessian, and the schedule (synchronous, pipelined,
# asynchronous in simulated time, threaded on the wall clock), on the paper's recovery with a push at 3 s.
# The threaded cases run in real time and alone (their results vary from run to run).
# Full campaign: 3 horizons x 3 intervals x 2 Hessians x 3 seeds x 4 modes = 216 cases.
question: >-
  What do the horizon, the interval, the Hessian and the schedule buy in control quality, and what do they cost
  in solve time against the 2 ms sample?
robot: ../config/scara.yaml
scenario: scenarios/tilt_recovery.yaml
duration: 8.0
# Uniform grids: every interval the swept `interval` long (first_interval 0).
set: {scenario.disturbances: [{push: {time: 3.0, duration: 0.05, force: [0.2, 0.1]}}],
      robot.control.mpc.first_interval: 0}
controllers:
  - {label: synchronous, controller: mpc, set: {robot.control.mpc.mode: synchronous}}
  - {label: pipelined, controller: mpc, set: {robot.control.mpc.mode: pipelined}}
  - {label: asynchronous, controller: mpc, set: {robot.control.mpc.mode: asynchronous}}
  - {label: threaded, controller: mpc, set: {robot.control.mpc.mode: threaded}}
sweep:
  - {key: robot.control.mpc.horizon, values: [15, 25, 35]}
  - {key: robot.control.mpc.interval, values: [0.02, 0.03, 0.05]}   # s
  - {key: robot.control.mpc.hessian, values: [gauss_newton, exact]}
seeds: [1, 2, 3]
log_every: 10
case_timeout: 900
metrics: [balanced, fell, pivot_settling_time, rms_pivot_error, rms_tilt, max_tilt, max_workspace_violation,
          fallback_samples, solves, solves_at_max_iterations, iterations_median, iterations_max,
          solve_time_median, solve_time_p99, solve_time_max]
report:
  - {plot: heatmap, x: robot.control.mpc.interval, y: robot.control.mpc.horizon, metric: rms_pivot_error,
     title: "RMS pivot error (mean over seeds and Hessians)"}
  - {plot: heatmap, x: robot.control.mpc.interval, y: robot.control.mpc.horizon, metric: solve_time_p99,
     title: "p99 solve time (mean over seeds and Hessians)"}
  - {plot: lines, x: robot.control.mpc.horizon, metric: solve_time_median, title: "Median solve time against the horizon"}
  - {plot: solve_times, title: "Solve times per mode"}
