# With a full battery the guard never trips: r1 plans, drives to (6, 2) and the mission ends.
test: r1 delivers to (6, 2) and the planner's mission succeeds
duration: 120s
expect:
  - reaches: { robot: r1, goal: [6, 2], within: 60s }
  - root: { host: tpu, status: SUCCESS }
