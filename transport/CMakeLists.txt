# The transports of the engine's action channels (docs/protocol.md): the protocol rules every
# transport's server side applies and the in-process channel (canopy::transport), and Fast DDS
# between processes (dds/, canopy::dds).
#
# Shared: the DDS transport, the agent and the tests that mix both must see one copy.
add_library(canopy_transport SHARED src/protocol.cpp src/in_process.cpp)
add_library(canopy::transport ALIAS canopy_transport)
target_include_directories(canopy_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_transport PUBLIC canopy::engine PRIVATE fmt::fmt canopy::warnings)
target_compile_features(canopy_transport PUBLIC cxx_std_20)

add_subdirectory(dds)
