# The patrol on the lab map with every kind of world event at once
# (../lab_blocked_goal.scenario.yaml): a box on goal (9, 5) from 5 s to 40 s, r1's battery
# drained at 60 s, r2 switched off at 70 s and on at 90 s. Nobody drives into the box, into r2's
# body or into each other; the planner's client on r2 fails within the lease; the boxed goal is
# reached once the box is gone, and r2 carries on once it is back.
test: the patrol on the lab map through a blocked goal, a drained battery and a power cycle
program: ../../patrol/patrol.task
world: ../lab.world.yaml
scenario: ../lab_blocked_goal.scenario.yaml
duration: 200s
expect:
  - no_collision: true
  - client_fails: { channel: /r2/navigate, after: power_off r2, within: 3s }
  - reaches: { robot: r3, goal: 2, after: 40s, within: 80s }
  - reaches: { robot: r2, goal: 0, after: 90s, within: 120s }
