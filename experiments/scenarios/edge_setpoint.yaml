# A set point 4 cm inside the workspace box's x_max (0.70 m) and the pendulum tilted toward the edge: to
# catch it the LQR's pivot runs past the limit; the NMPC keeps it inside (workspace constraint).
duration: 6.0                          # s
initial:
  pivot: [0.66, 0.10]                  # m, world frame
  elbow: positive                      # q2 > 0
  dq: [0.0, 0.0]                       # rad/s
  tilt: [0.0, 0.05]                    # rad, (alpha, beta), world frame: beta > 0 leans toward +x
  tilt_rate: [0.0, 0.0]                # rad/s
setpoint: [0.66, 0.10]                 # m, x0 of the pivot
disturbances: []
sensors: nominal
