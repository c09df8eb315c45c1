program: ../../../../examples/patrol/patrol.task
duraton: 100s
expect:
  - reachs: { robot: r1, goal: 1 }
  - node: { host: tpu, path: main, status: RUNING, at: 1s }
