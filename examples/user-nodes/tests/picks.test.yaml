# The picker's actions are C++ nodes of a plugin (warehouse_nodes.cpp), loaded with
# `canopy test --plugin build/examples/user-nodes/libwarehouse_nodes.so examples/user-nodes`.
# Shelf 4 has items, so p1 picks three, 250 ms each, and the mission succeeds.
test: p1 picks three items from shelf 4
program: ../programs/warehouse.task
world: ../world.yaml
duration: 10s
expect:
  - node: { host: p1, path: "fetch/Fetch#1/if/Sequence/PickItems", status: RUNNING, at: 0.5s }
  - node: { host: p1, path: "fetch/Fetch#1/if/Sequence/PickItems", never: FAILURE }
  - root: { host: tpu, status: SUCCESS }
