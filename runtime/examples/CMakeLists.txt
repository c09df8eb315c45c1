# A user-node plugin: the same CANOPY_REGISTER_NODE a program uses, loaded with
# NodeRegistry::loadPlugin(path). tests/runtime/example_nodes_test.cpp runs it.
add_library(canopy_example_nav_nodes MODULE nav_nodes/nav_nodes.cpp)
target_link_libraries(canopy_example_nav_nodes PRIVATE canopy::runtime canopy::warnings)
find_package(Threads REQUIRED)
target_link_libraries(canopy_example_nav_nodes PRIVATE Threads::Threads)
