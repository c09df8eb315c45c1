# A box on goal 3, where r3 drives first, from 1 s to 40 s: r3's plans fail, its recovery tree
# runs, and once the box is gone it reaches goal 3, late but in order.
test: a blocked goal runs r3's recovery and is reached once the box is gone
scenario: ../blocked-goal.yaml
duration: 200s
expect:
  - recovery: { robot: r3, within: 40s }
  - reaches: { robot: r3, goal: 3, after: 40s, within: 120s }
  - order: { robot: r3, goals: [2, 3, 0] }
  - no_collision: true
