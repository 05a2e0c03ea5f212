# The paper's start: the pendulum released at a tilt; balance it and bring the pivot back to x0.
duration: 60.0                         # s
initial:
  pivot: [0.45, 0.30]                  # m, world frame
  elbow: positive                      # q2 > 0
  dq: [0.0, 0.0]                       # rad/s
  tilt: [0.05, -0.04]                  # rad, (alpha, beta), world frame
  tilt_rate: [0.0, 0.0]                # rad/s
setpoint: [0.45, 0.30]                 # m, x0 of the pivot
disturbances: []
sensors: nominal
