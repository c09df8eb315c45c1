# r3 loses power at 10 s and gets it back at 30 s: the planner's client on r3 fails within the
# lease, r1 carries on, r2 (behind r3 on the way to (1, 5)) finds r3's body in its way and runs
# its recoveries, and r3, switched on where it stopped, receives its goal again.
events:
  - at: 10.0
    type: power_off
    robot: r3
  - at: 30.0
    type: power_on
    robot: r3
