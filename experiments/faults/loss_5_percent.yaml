# 5 % of the datagrams lost at random in each direction (docs/realtime.md "Fault injection").
seed: 1
link:
  to_robot: {loss: 0.05}
  to_controller: {loss: 0.05}
