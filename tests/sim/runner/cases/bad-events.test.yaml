program: ../../../../examples/patrol/patrol.task
duration: 100s
events:
  - { at: 5.0, type: power_off, robot: r9 }
  - { at: 150.0, type: battery, robot: r1, level: 0.5 }
expect:
  - laps: 1
