program: ../../../../examples/patrol/patrol.task
duration: 100s
events:
  - { at: 5.0, type: network, robot: r7, loss: 30%, for: 10 }
expect:
  - laps: 1
