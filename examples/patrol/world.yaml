# The paper's lab for examples/patrol/patrol.task: three robots, each starting at a different
# vertex of the patrol rectangle, each with its dock just outside its start (docs/simulator.md).
map: ../maps/lab.yaml
seed: 1
defaults:
  radius: 0.2
  max_speed: 0.5
robots:
  r1:
    start: [1.0, 1.0, 0.0]
    dock: [0.5, 1.0, 0.0]
  r2:
    start: [9.0, 1.0, 1.57]
    dock: [9.5, 1.0, 1.57]
  r3:
    start: [9.0, 5.0, 3.14]
    dock: [9.5, 5.0, 3.14]
