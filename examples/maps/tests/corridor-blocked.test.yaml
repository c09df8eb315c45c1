# Two robots cross the corridor map and back (corridor.task); a cart cuts the corridor from
# 10 s to 30 s (../corridor_blocked.scenario.yaml). Planning fails while it stands there, the
# robots wait and try again, and once it is gone they cross: nobody drives into the cart or
# into each other.
test: two robots wait for a cart across the corridor, then cross
program: ../corridor.task
world: ../corridor.world.yaml
scenario: ../corridor_blocked.scenario.yaml
duration: 240s
expect:
  - reaches: { robot: r1, goal: [18.5, 1.5], after: 30s, within: 90s }
  - reaches: { robot: r2, goal: [18.5, 2.5], after: 30s, within: 90s }
  - reaches: { robot: r1, goal: [1.5, 1.5], after: 90s, within: 200s }
  - no_collision: true
