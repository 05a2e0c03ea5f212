# The Hall reading alpha_E delivers an impossible 1e6 rad for one sample at t = 3 s (a converter fault).
seed: 1
sensors:
  - {at: 3.0, duration: 0.002, kind: out_of_range, channel: alpha, value: 1.0e6}
