# The corridor map with two robots in its west room (corridor.task). docs/simulator.md describes
# every key.
map: corridor.yaml
seed: 1
defaults:
  radius: 0.2
  max_speed: 0.5
robots:
  r1: { start: [1.5, 1.5, 0.0], dock: [0.5, 0.5, 0.0] }
  r2: { start: [1.5, 2.5, 0.0], dock: [0.5, 3.5, 0.0] }
