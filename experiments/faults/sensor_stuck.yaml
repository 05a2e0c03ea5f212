# The Hall reading beta_E stuck at its last value for 0.5 s from t = 3 s.
seed: 1
sensors:
  - {at: 3.0, duration: 0.5, kind: stuck, channel: beta}
