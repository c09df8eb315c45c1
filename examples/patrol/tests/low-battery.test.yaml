# r1's battery drops to 10% at 8 s: its drive halts, its recovery tree backs it up to its dock,
# it charges to 90%, and it takes its goal again.
test: a low battery sends r1 to its dock, and it patrols on after charging
scenario: ../low-battery.yaml
duration: 300s
expect:
  - recovery: { robot: r1, node: "Recover#1", within: 10s }
  - reaches: { robot: r1, goal: 1, after: 40s, within: 200s }
  - order: { robot: r1, goals: [0, 1, 2] }
  - no_collision: true
