program: ../../../../examples/patrol/patrol.task
duration: 100s
expect:
  - laps: { count: 1, within: 150s }
  - reaches: { robot: r1, goal: 1, after: 30s, within: 20s }
