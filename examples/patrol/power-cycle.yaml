# r3 loses power at 10 s and gets it back at 30 s: the planner's client on r3 fails within the
# lease, r1 and r2 carry on, and the restarted r3 (at its start pose) receives its goal again.
events:
  - at: 10.0
    type: power_off
    robot: r3
  - at: 30.0
    type: power_on
    robot: r3
