program: ../../../../examples/patrol/patrol.task
duration: 100s
expect:
  - reaches: { robot: r4, goal: 1 }
  - order: { robot: r1, goals: [0, 7] }
