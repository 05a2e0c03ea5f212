# Every datagram 0.2 ms late plus up to 0.8 ms of jitter, in both directions.
seed: 1
link:
  to_robot: {delay: 0.0002, jitter: 0.0008}
  to_controller: {delay: 0.0002, jitter: 0.0008}
