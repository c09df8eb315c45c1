# The paper's experiment: three robots patrol the rectangle's vertices, each from its own.
test: every robot patrols two laps in order, without a collision
duration: 300s
laps: 2
expect:
  - laps: { count: 2, within: 200s }
  - order: { robot: r1, goals: [0, 1, 2, 3, 0] }
  - order: { robot: r2, goals: [1, 2, 3, 0, 1] }
  - order: { robot: r3, goals: [2, 3, 0, 1, 2] }
  - no_collision: true
  - recovery: { robot: r1, never: true }
