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

# Limits of the pivot in the world frame (monitored, later constraints of the NMPC).
workspace:
  reach: [0.25, 0.75]                  # m, annulus around joint 1: reach[0] <= |p| <= reach[1]
  box: {x: [0.0, 0.70], y: [-0.50, 0.60]}   # m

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
