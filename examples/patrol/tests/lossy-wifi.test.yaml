# The patrol on lossy Wi-Fi (../lossy-wifi.yaml): 10% loss, then 30%, and r2's link cut for 5 s.
# The laps are completed in order (no goal lost, none skipped), r2's client fails within the
# lease of the cut and r2 carries on once its link is back.
test: the patrol completes its laps at 10% and 30% loss and through a 5 s cut of r2's link
scenario: ../lossy-wifi.yaml
duration: 300s
laps: 2
expect:
  - laps: { count: 2, within: 250s }
  - order: { robot: r1, goals: [0, 1, 2, 3, 0] }
  - order: { robot: r2, goals: [1, 2, 3, 0, 1] }
  - order: { robot: r3, goals: [2, 3, 0, 1, 2] }
  - client_fails: { channel: /r2/navigate, after: 70s, within: 3s }
  - reaches: { robot: r2, goal: 0, after: 75s, within: 140s }
  - no_collision: true
