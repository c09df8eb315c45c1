# The planner loses power at 20 s and is back at 25 s while every robot drives. The robots finish
# the goals they have (nothing halts); the new planner's first goal to a robot still running the
# same command is adopted, and the others' clients carry on. A restarted planner has lost its
# blackboard, so each Patrol starts again from its first goal: the patrol goes on, just later.
events:
  - { at: 20.0, type: power_off, robot: tpu }
  - { at: 25.0, type: power_on, robot: tpu }
