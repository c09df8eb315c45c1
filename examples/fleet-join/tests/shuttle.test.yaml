# Both Turtles join at the start; the planner's `for each` gives each its own shuttle between
# the two stations, and they pass each other on the way without touching.
test: every Turtle that joins shuttles between the stations
duration: 120s
expect:
  - no_collision: true
  - root: { host: tpu, status: RUNNING }
  - reaches: { robot: t1, goal: [4, 0], within: 30s }
  - reaches: { robot: t2, goal: [4, 0], after: 30s, within: 60s }
