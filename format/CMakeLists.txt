# canopy::format — the floor both the compiler and the engine stand on: values and durations,
# node kinds, tree specs and the tree text format, the expression instruction set (its verifier,
# assembler and disassembler), the bundle manifest and channel names (docs/bundle-format.md).
# It runs nothing: it describes what a host ticks and reads and writes it.
#
# Shared, like the engine: the `canopy` program links the compiler and the engine, and both
# need the one copy of these types.

add_library(canopy_format SHARED
  src/bundle.cpp
  src/channel_names.cpp
  src/duration.cpp
  src/expression.cpp
  src/node_kind.cpp
  src/node_manifest.cpp
  src/status.cpp
  src/text_util.cpp
  src/tree_format.cpp
  src/tree_spec.cpp
  src/value.cpp
)
add_library(canopy::format ALIAS canopy_format)
target_include_directories(canopy_format PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(canopy_format
  PUBLIC fmt::fmt
  PRIVATE nlohmann_json::nlohmann_json canopy::warnings)
target_compile_features(canopy_format PUBLIC cxx_std_20)
# Calls between the library's own functions would otherwise go through the PLT (ELF
# interposition), which blocks inlining on the load path (docs/performance.md).
target_compile_options(canopy_format PRIVATE -fno-semantic-interposition)
