# r1 in the paper's lab (examples/maps/lab.yaml), its dock just behind its start.
map: ../maps/lab.yaml
seed: 1
defaults:
  radius: 0.2
  max_speed: 0.5
robots:
  r1: { start: [1.0, 1.0, 0.0], dock: [0.5, 1.0, 0.0] }
