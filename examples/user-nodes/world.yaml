# A place for the picker p1 to stand: it has no navigation, so only its start matters to
# `canopy test`, which gives every robot a body in a world.
map: ../maps/lab.yaml
seed: 1
robots:
  p1: { start: [1.0, 1.0, 0.0], dock: [0.5, 1.0, 0.0] }
