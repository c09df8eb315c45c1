# The paper's experiment on the lab map: three robots, each at a different vertex of the patrol
# rectangle of examples/patrol/patrol.task, docks in the room's corners. docs/simulator.md
# describes every key.
map: lab.yaml
seed: 1
defaults:
  radius: 0.2
  max_speed: 0.5
robots:
  r1: { start: [1.0, 1.0, 0.0], dock: [0.5, 0.5, 0.0] }
  r2: { start: [9.0, 1.0, 1.57], dock: [9.5, 0.5, 0.0] }
  r3: { start: [9.0, 5.0, 3.14], dock: [9.5, 5.5, 0.0] }
