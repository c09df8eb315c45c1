# The transports of the engine's action channels: Fast DDS between processes (dds/,
# canopy::dds, docs/protocol.md).
add_subdirectory(dds)
