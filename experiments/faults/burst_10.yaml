# 10 consecutive samples (20 ms) without any datagram in either direction, from t = 3 s: the controller's
# watchdog (10 samples) and the robot's command timeout (20 ms) both run out.
seed: 1
link:
  bursts:
    - {at: 3.0, samples: 10, direction: both}
