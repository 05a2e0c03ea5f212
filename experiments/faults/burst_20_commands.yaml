# 20 consecutive commands lost on the way to the robot from t = 3 s (the states still arrive): the robot's
# watchdogs stop it.
seed: 1
link:
  bursts:
    - {at: 3.0, samples: 20, direction: to_robot}
