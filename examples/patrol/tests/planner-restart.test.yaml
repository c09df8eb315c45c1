# The planner loses power at 20 s and is back at 25 s while every robot drives (the scenario
# says how it goes on): two laps each, just later.
test: a planner restarted while every robot is busy, and the patrol goes on
scenario: ../planner-restart.yaml
duration: 300s
laps: 2
expect:
  - laps: { count: 2, within: 250s }
  - reaches: { robot: r2, goal: 1, after: 25s, within: 80s }
  - no_collision: true
