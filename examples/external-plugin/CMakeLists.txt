# A robot's own nodes in its own repository: a tote lifter's lift (lift_nodes.cpp) as a node
# plugin built against an installed canopy, and a program that uses them (programs/). Build it
# against the .deb (canopy-dev) or any prefix:
#
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/opt/canopy && cmake --build build
#   canopy check --nodes build/nodes.json programs/lift-round.task
#   canopy sim programs/lift-round.task --nodes build/nodes.json --plugin build/liblift_nodes.so --laps 1 --speed 5
cmake_minimum_required(VERSION 3.25)
project(lifter LANGUAGES CXX)

find_package(canopy 0.2 REQUIRED)

# liblift_nodes.so, and build/nodes.json written from it by `canopy nodes` at build time.
canopy_add_node_plugin(lift_nodes SOURCES lift_nodes.cpp)
