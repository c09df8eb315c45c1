program: ../../../../examples/patrol/patrol.task
duration: 100s
events:
  - { at: 5.0, type: network, loss: 0.3, for: 10 }
expect:
  - laps: 1
