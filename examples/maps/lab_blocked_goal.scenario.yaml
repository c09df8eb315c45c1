# A box on the patrol's goal (9, 5) from t = 5 s to t = 40 s, r1's battery drained at 60 s, and
# r2 powered off at 70 s and back on at 90 s.
events:
  - { at: 5.0, type: obstacle_add, id: box, shape: rect, min: [8.7, 4.7], max: [9.3, 5.3] }
  - { at: 40.0, type: obstacle_remove, id: box }
  - { at: 60.0, type: battery, robot: r1, level: 0.1 }
  - { at: 70.0, type: power_off, robot: r2 }
  - { at: 90.0, type: power_on, robot: r2 }
