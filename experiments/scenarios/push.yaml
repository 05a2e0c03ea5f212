# A push on the pendulum's tip while it balances at rest.
duration: 12.0                         # s
initial:
  pivot: [0.45, 0.30]                  # m, world frame
  elbow: positive                      # q2 > 0
  dq: [0.0, 0.0]                       # rad/s
  tilt: [0.0, 0.0]                     # rad, (alpha, beta), world frame
  tilt_rate: [0.0, 0.0]                # rad/s
setpoint: [0.45, 0.30]                 # m, x0 of the pivot
disturbances:
  - push: {time: 2.0, duration: 0.05, force: [0.2, 0.1]}   # s, s, N at the tip (world x, y): 0.4 rad/s of tilt rate
sensors: nominal
