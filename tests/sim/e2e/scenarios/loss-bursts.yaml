# SimPatrol.ScriptedLossBurstsCutARobotOffOverDdsAndItComesBack: the fleet at 10% from 5 s,
# and r2 cut off (100%) from 20 s for 20 s simulated: 4 s of wall clock at the test's speed 5,
# twice the agents' 2 s lease, so the planner must lose r2 and find it again.
events:
  - { at: 5.0, type: network, loss: 10%, for: 80.0 }
  - { at: 20.0, type: network, robot: r2, loss: 100%, for: 20.0 }
