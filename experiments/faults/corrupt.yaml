# 5 % of the datagrams with one bit flipped on the way, in both directions (the CRC rejects them).
seed: 1
link:
  to_robot: {corrupt: 0.05}
  to_controller: {corrupt: 0.05}
