# scara-balance default robot file. SI units and radians; every key is required unless marked optional.
# Where the numbers come from: docs/model.md, "Default parameters".

gravity: 9.81                     # m/s^2, along -z of the world frame

# The nominal model: what the controllers assume.
robot:
  link1: {length: 0.45, com: 0.225, mass: 8.0, inertia: 0.15}    # m, m (joint to COM), kg, kg m^2 (about COM, vertical)
  link2: {length: 0.35, com: 0.175, mass: 4.0, inertia: 0.045}   # link 2 ends at the pivot (end effector)
  gear_ratio: [100, 100]               # harmonic drive ratio, motor turns per joint turn
  rotor_inertia: [6.8e-6, 6.8e-6]      # kg m^2, motor side; n^2 * Jr is reflected to the joint
  torque_limit: [40, 20]               # N m, joint side
  velocity_limit: [7.0, 7.0]           # rad/s
  joint_limit: [[-2.6, 2.6], [-2.6, 2.6]]   # rad, [lower, upper] per joint

pendulum: {mass: 0.12, length: 0.7, com: 0.35, inertia: 0.0196}   # kg, m, m (pivot to COM), kg m^2 about the pivot (transverse)

# Limits of the pivot in the world frame: monitored by the plant (workspace_limit events) and constraints of
# the NMPC (control.mpc.workspace_penalty: hard or exact L1).
workspace:
  reach: [0.25, 0.75]                  # m, annulus around joint 1: reach[0] <= |p| <= reach[1]
  box: {x: [0.0, 0.70], y: [-0.50, 0.60]}   # m

# The controllers (the paper's loop: estimation, decoupled LQR, InvKinAcc, dynamic compensation).
control:
  sample_period: 0.002                 # s
  computation_delay: 0                 # samples (0 or 1): the torque computed from a sample is applied that many samples later
                                       # in simulation (the synchronous NMPC predicts over it; on a robot over the answers' time since their state was due)
  estimation:
    joint_rate_cutoff: 80.0            # Hz, first-order low-pass on the differentiated encoder angles
    tilt_rate: {method: filtered_difference, cutoff: 10.0}   # Hz; or {method: kalman, process_noise: rad/s^2, measurement_noise: rad}
    tilt_offset: [2.0e-3, -1.0e-3]     # rad, (alpha_E, beta_E) Hall offset found at start-up, subtracted in the EE frame
  lqr:                                 # per plane: states (angle, angle rate, pivot position, pivot velocity), input pivot acceleration
    Q: [2000.0, 100.0, 400.0, 40.0]    # 1/rad^2, s^2/rad^2, 1/m^2, s^2/m^2
    R: 1.0                             # s^4/m^2
  friction_compensation:               # F~ of eq. 13: "none", or a 5-segment polygon per joint (Fig. 5), joint side
    joint1: {velocity: [-2.0, -0.5, -0.03, 0.03, 0.5, 2.0], torque: [-5.0, -2.75, -2.74, 2.74, 2.75, 5.0]}   # rad/s, N m
    joint2: {velocity: [-2.0, -0.5, -0.03, 0.03, 0.5, 2.0], torque: [-2.8, -1.6, -1.64, 1.64, 1.6, 2.8]}
  friction_lookahead: 0.004            # s: F~ is evaluated at the rate asked for this far ahead, dq + ddq_s * 0.004
  mpc:                                 # receding-horizon NMPC on the full coupled model (--controller mpc)
    horizon: 10                        # shooting intervals N (docs/performance.md "The real-time levers")
    interval: 0.07                     # s, intervals 1..N-1
    first_interval: 0.03               # s, interval 0 (its torque is applied next): at most `interval`, 0 = `interval`;
                                       # 0.03 + 9 x 0.07 = 0.66 s of horizon
    rk4_steps: 1                       # RK4 steps per interval
    weights:                           # stage cost per second of horizon (docs/control.md "NMPC")
      tilt: 2000.0                     # 1/(rad^2 s), alpha and beta
      tilt_rate: 100.0                 # 1/((rad/s)^2 s)
      pivot: 1000.0                    # 1/(m^2 s), pivot position error to the set point x0 (2.5x the LQR's Q, docs/control.md)
      pivot_velocity: 100.0            # 1/((m/s)^2 s)
      joint_rate: 0.1                  # 1/((rad/s)^2 s)
      torque: 0.1                      # 1/((N m)^2 s), rigid-body joint torque
    tilt_bound: 0.4                    # rad, |alpha|, |beta| at every node; or "none"
    workspace_penalty: 300.0           # per m, the weight of the penalty on leaving the workspace; or "hard" (constraints)
    workspace_penalty_width: 0.005     # m, the penalty smoothed over this width in the cost (softplus); 0: the exact L1
                                       # penalty on slack variables (docs/control.md "Workspace")
    hessian: gauss_newton              # or "exact" (with the constraints' curvature), "lbfgs" (Ipopt's limited-memory quasi-Newton)
    linear_solver: ldl                 # KKT factorisation: "ldl" (SuiteSparse LDL behind Ipopt's MA27 interface) or "mumps"
    mode: synchronous                  # a solve per sample from its estimate; or "pipelined": each sample answered at once with
                                       # the command solved during the previous period for the state predicted for it (with the
                                       # plan's local feedback on the prediction's error), then the solve for the next sample;
                                       # or "asynchronous": a solve every solver_period, its plan used one solver_period
                                       # later at the current time with local feedback (docs/control.md); or "threaded":
                                       # the solver in its own thread, the newest plan used with the same feedback, the
                                       # loop paced to the wall clock
    solver_period: 0.01                # s, asynchronous: between solves; threaded: at least between solve starts
    local_feedback: plan               # while a plan is followed (a sample whose solve is not usable; pipelined, asynchronous and
                                       # threaded: between solves) u = u_plan + K (x_plan - x), K the plan's own
                                       # time-varying LQR (N m per state unit; none for a saturated torque); "plan_constrained" (with
                                       # every active constraint's curvature), "equilibrium" (the set point's LQR at the sample period)
                                       # or "none" (docs/control.md "Following a plan")
    delay_compensation: true           # asynchronous and threaded: solve from the state predicted (nominal model, active plan
                                       # followed) for when the plan takes over (a solver_period ahead; threaded: the median
                                       # of the recent solve times); false: from the estimate
    prepare_next_solve: true           # synchronous and pipelined: after each command, while time is left, the next solve's
                                       # shifted start and its gains (or, without warm_start_feedback, its interval Jacobians)
                                       # are prepared (NmpcSolver::PrepareNext)
    stopped_solve: iterate             # a warm-started solve stopped at its deadline after an iteration or more answers its sample
                                       # with the point it stopped at (law "iterate"; synchronous: its first torque; pipelined:
                                       # its plan with gains); "plan": the last plan is followed instead, as after a failed solve
    max_plan_age: 0.05                 # s, an older plan is not followed (the LQR's command is);
                                       # threaded: also the solve deadline when shorter than max_solve_time
    warm_start: true                   # from the previous solution shifted in time, primal and dual (false: always cold)
    warm_start_feedback: true          # the shifted start moved to the solve's x_0 by the plan's own sensitivity (its LQR with
                                       # the constraints' curvature), rolled out through the model: one iteration fewer
    advanced_step: false               # with prepare_next_solve, the preparation first solves the next problem for the state
                                       # the shifted plan predicts, and the solve starts from that optimum moved to its x_0 by
                                       # its gains: fewer iterations in the solve, a second solve per sample between samples
                                       # (docs/performance.md "The real-time levers")
    max_solve_time: 0.5                # s, wall clock per solve; a late or failed solve is replaced by the LQR's command.
                                       # The synchronous and asynchronous modes treat a solve as instantaneous in simulated
                                       # time, so this only guards against stuck solves (synchronous on the robot: it must
                                       # fit the sample period); the threaded mode runs on the wall clock. benchmarks/mpc_timing
                                       # measures the real times against the 2 ms period (docs/performance.md).
    max_iterations: 100                # Ipopt iterations per solve
    tolerance: 1.0e-4                  # Ipopt tol and constr_viol_tol (1e-6 costs a warm iteration more, docs/performance.md)
  safe_stop:                           # on a robot (run --robot): a trigger makes the supervisor brake the joints to rest, then
                                       # ask the drives off and end the run (docs/realtime.md "Safe stop"); each trigger or "off"
    max_tilt: 0.35                     # rad, |alpha| or |beta| of the estimate beyond this: the pendulum has fallen
    workspace_margin: 0.03             # m, the estimated pivot this far outside the workspace
    joint_limit_margin: 0.05           # rad, an encoder angle this close to its joint limit
    max_joint_step: 0.05               # rad, an encoder angle changing this much in one sample: a sensor fault
    max_tilt_step: 0.05                # rad, a Hall reading changing this much in one sample: a sensor fault
    braking_damping: [20.0, 8.0]       # N m s/rad: the braking torque -D dq, within the torque limits
    rest_velocity: 0.02                # rad/s: both joints slower than this: at rest, drives off
    max_braking_time: 1.0              # s: drives off after this even when not at rest
  realtime:                            # the real-time runner on a robot (run --robot; docs/realtime.md)
    priority: 80                       # SCHED_FIFO priority of the loop thread (1..99), when the user may set it
    loop_cpu: 1                        # CPU of the loop thread; -1: any
    solver_cpu: 0                      # CPU of the threaded NMPC's solver thread; -1: any
    watchdog_samples: 10               # no valid state from the robot for this many samples: drives off, the run ends (exit 3)
    command_timeout: 0.02              # s, each command's timeout_us: the robot stops when the next command is later
    mpc_max_solve_time: 0.0015         # s, wall clock: the synchronous and asynchronous NMPC's deadline per solve on a robot;
                                       # a solve starts no iteration that would not fit it, and the LQR's command replaces a
                                       # solve that did not finish (the rest of the 2 ms cycle, 0.5 ms, is left for the loop and
                                       # the link; docs/realtime.md)
    mpc_prepare_margin: 0.0001         # s: the pipelined NMPC's solve for the next sample ends this long before that sample's
                                       # state is due (the loop's own work; a solve does not start an iteration that would
                                       # not fit)

# The simulated robot.
plant:
  seed: 1                              # seeds the friction variation and the sensor noise
  substep: 1.0e-4                      # s, RK4 step (at most 1e-4)
  fall_tilt: 0.5                       # rad, |alpha| or |beta| beyond this: fallen, the run halts
  true_parameters: nominal             # or a mapping {robot: {...}, pendulum: {...}} of keys that differ
  friction:                            # per joint, joint side; "friction: none" switches it off
    coulomb: [2.0, 1.2]                # N m
    viscous: [1.5, 0.8]                # N m s/rad
    stribeck_torque: [1.0, 0.6]        # N m, extra breakaway torque at zero speed
    stribeck_velocity: [0.05, 0.05]    # rad/s
    ripple_amplitude: [0.3, 0.2]       # N m, position-dependent (harmonic drive)
    ripple_period: [0.0628, 0.0628]    # rad of joint angle
    variation: 0.1                     # relative run-to-run spread of coulomb, viscous, stribeck_torque (seeded)
  elasticity:                          # two-mass joints; "elasticity: none" makes them rigid
    stiffness: [2.5e4, 1.0e4]          # N m/rad, joint side
    damping: [30.0, 8.0]               # N m s/rad, joint side (about 10 % of critical for the link mode)
  sensors:
    joint_encoder: {counts_per_rev: [4096, 4096]}   # counts per motor revolution (motor side, before the gear)
    tilt:                              # Hall sensors in the end effector: angles in the end-effector frame
      type: hall                       # or "encoder" with counts_per_rev (e.g. 4096) and offset
      quantization: 0.003              # rad, converter step
      noise_std: 5.0e-4                # rad, white noise on each angle
      offset: [2.0e-3, -1.0e-3]        # rad, (alpha_E, beta_E)
