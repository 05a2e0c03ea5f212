# Joint 1's encoder reads 0 for 0.1 s from t = 3 s.
seed: 1
sensors:
  - {at: 3.0, duration: 0.1, kind: dropout, channel: q1}
