# The simulated fleet (docs/simulator.md), in the order a run uses it: the world a robot lives
# in (world/), its telemetry over DDS (telemetry/), the std.nav nodes on it as a node plugin
# (nav/), and `canopy sim`'s launcher (launcher/).
add_subdirectory(world)
add_subdirectory(telemetry)
add_subdirectory(nav)
add_subdirectory(launcher)
add_subdirectory(runner)
