# Model mismatch: the plant's pendulum is 0.8x as long as the controllers' model (centre of mass with it,
# inertia about the pivot x 0.8^2); recovery from the paper's tilt.
duration: 10.0                         # s
initial:
  pivot: [0.45, 0.30]                  # m, world frame
  elbow: positive                      # q2 > 0
  dq: [0.0, 0.0]                       # rad/s
  tilt: [0.05, -0.04]                  # rad, (alpha, beta), world frame
  tilt_rate: [0.0, 0.0]                # rad/s
setpoint: [0.45, 0.30]                 # m, x0 of the pivot
disturbances: []
sensors: nominal
mismatch: {pendulum_length: 0.8}        # factor on the plant's pendulum length (optional key; 1 = none)
