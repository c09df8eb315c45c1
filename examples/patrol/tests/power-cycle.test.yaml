# r3 loses power at 10 s and gets it back at 30 s: the planner's client on r3 fails within the
# lease, r1 carries on, r2 finds r3's body in its way and runs its recoveries, and r3, switched
# on where it stopped, takes its goal again.
test: a powered-off robot fails its client within the lease and carries on when back
scenario: ../power-cycle.yaml
duration: 300s
expect:
  - client_fails: { channel: /r3/navigate, after: power_off r3, within: 3s }
  - reaches: { robot: r1, goal: 2, within: 60s }
  - order: { robot: r3, goals: [2, 3, 0, 1] }
  - no_collision: true
