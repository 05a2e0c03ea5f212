# 5 % of the datagrams duplicated and 5 % held back behind the next one, in both directions.
seed: 1
link:
  to_robot: {duplicate: 0.05, reorder: 0.05}
  to_controller: {duplicate: 0.05, reorder: 0.05}
