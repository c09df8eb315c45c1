# The battery drops to 10% at 5 s, on the way: the reactive guard halts the drive at once, the
# fallback backs r1 up to its dock, and the delivery counts as handled (the fallback succeeds).
test: a low battery halts the delivery and r1 docks
duration: 120s
events:
  - { at: 5.0, type: battery, robot: r1, level: 0.1 }
expect:
  - node: { host: r1, path: "deliver/Deliver#1/Fallback/BackUp", status: RUNNING, at: 6s }
  - root: { host: tpu, status: SUCCESS }
