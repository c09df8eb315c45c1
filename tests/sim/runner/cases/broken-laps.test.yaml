# Expects what the patrol cannot do: ten laps in 50 s. `canopy test` must fail it, at 50 s,
# saying what it saw.
test: a false expectation
program: ../../../../examples/patrol/patrol.task
duration: 100s
expect:
  - laps: { count: 10, within: 50s }
