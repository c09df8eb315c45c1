# The planner loses power at 20 s and is back at 25 s while every robot drives: the robots finish
# the goals they have (nothing halts), the new planner's first goal to each robot is adopted by
# the goal it is already running, and the patrol goes on without a goal skipped.
test: a planner restarted while every robot is busy loses no goal and repeats none
duration: 300s
laps: 2
events:
  - { at: 20.0, type: power_off, robot: tpu }
  - { at: 25.0, type: power_on, robot: tpu }
expect:
  - laps: { count: 2, within: 250s }
  - order: { robot: r1, goals: [0, 1, 2, 3, 0, 1, 2, 3] }
  - order: { robot: r2, goals: [1, 2, 3, 0, 1, 2, 3, 0] }
  - order: { robot: r3, goals: [2, 3, 0, 1, 2, 3, 0, 1] }
  - no_collision: true
