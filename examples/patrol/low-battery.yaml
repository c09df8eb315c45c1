# r1's battery drops to 10% at 8 s: its drive is halted, its recovery tree backs it up to its
# dock, where it charges to 90% before it takes its goal again.
events:
  - at: 8.0
    type: battery
    robot: r1
    level: 0.1
