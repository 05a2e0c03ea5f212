# 8 consecutive samples (16 ms) without any datagram in either direction, from t = 3 s.
seed: 1
link:
  bursts:
    - {at: 3.0, samples: 8, direction: both}
