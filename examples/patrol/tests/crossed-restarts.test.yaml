# r3 loses power on its way to goal 2, the planner restarts while r3 is off, and r3 comes back:
# the new planner's first goal for r3 is goal 2 again, the command r3's first life was running
# when it died. r3's new life must run it, not "resume" a goal that died with the old life (the
# in-process channel once kept the old server's resync state across the power cycle, and r3
# waited for ever; found by the soak, bench/sim/soak).
test: a robot and the planner restarted in turn, the robot's goal the planner's first
duration: 300s
events:
  - { at: 50.0, type: power_off, robot: r3 }
  - { at: 51.0, type: power_off, robot: tpu }
  - { at: 53.0, type: power_on, robot: tpu }
  - { at: 58.0, type: power_on, robot: r3 }
expect:
  - reaches: { robot: r3, goal: 2, after: 58s, within: 120s }
  - reaches: { robot: r3, goal: 3, after: 58s, within: 160s }
  - no_collision: true
