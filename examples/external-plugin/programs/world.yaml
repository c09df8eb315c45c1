# The yard of lift-round.task: a 6 x 4 m room, one lifter at each of two opposite stations,
# each with its dock in the corner behind it (canopy's docs/simulator.md describes every key).
map: yard.yaml
seed: 1
defaults:
  radius: 0.2
  max_speed: 0.5
robots:
  l1: { start: [1.0, 1.0, 0.0], dock: [0.5, 0.5, 0.0] }
  l2: { start: [5.0, 3.0, 3.14], dock: [5.5, 3.5, 0.0] }
