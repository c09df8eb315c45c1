# Two Turtles that join the fleet at run time (`robot *: Turtle`): they are not named in the
# program, so `canopy test` starts them as robots of its open type.
map: floor.yaml
seed: 1
defaults:
  radius: 0.2
  max_speed: 0.5
robots:
  t1: { start: [0.0, 0.5, 0.0], dock: [-1.0, 3.5, 0.0] }
  t2: { start: [4.0, -0.5, 3.14], dock: [7.0, 3.5, 0.0] }
