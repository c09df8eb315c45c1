program: ../../../../examples/patrol/patrol.task
duration: 100s
expect: [ { laps: 2 }
