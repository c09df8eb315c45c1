# An obstacle across the corridor of corridor.yaml from t = 10 s to t = 30 s.
events:
  - { at: 10.0, type: obstacle_add, id: cart, shape: rect, min: [9.8, 1.3], max: [10.2, 2.7] }
  - { at: 30.0, type: obstacle_remove, id: cart }
