# One sample of the Hall reading alpha_E 0.1 rad off, at t = 3 s.
seed: 1
sensors:
  - {at: 3.0, duration: 0.002, kind: spike, channel: alpha, value: 0.1}
