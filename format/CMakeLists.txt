# canopy::format — the floor both the compiler and the engine stand on: values and durations,
# node kinds, tree specs and the tree text format, the expression instruction set (its verifier,
# assembler and disassembler), the bundle manifest and channel names (docs/bundle-format.md).
# It runs nothing: it describes what a host ticks and reads and writes it.
#
# Shared, like the engine: the `canopy` program links the compiler and the engine, and both
# need the one copy of these types.

find_package(OpenSSL REQUIRED)
find_package(simdjson REQUIRED)

add_library(canopy_format SHARED
  src/bundle.cpp
  src/channel_names.cpp
  src/duration.cpp
  src/expression.cpp
  src/node_kind.cpp
  src/node_manifest.cpp
  src/spelling.cpp
  src/status.cpp
  src/text_util.cpp
  src/tree_format.cpp
  src/tree_spec.cpp
  src/value.cpp
  src/xml.cpp
)
add_library(canopy::format ALIAS canopy_format)
target_include_directories(canopy_format PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(canopy_format
  PUBLIC fmt::fmt
  PRIVATE nlohmann_json::nlohmann_json OpenSSL::Crypto simdjson::simdjson canopy::warnings)
target_compile_features(canopy_format PUBLIC cxx_std_20)
# Calls between the library's own functions would otherwise go through the PLT (ELF
# interposition), which blocks inlining on the load path (docs/performance.md).
target_compile_options(canopy_format PRIVATE -fno-semantic-interposition)

# canopy/format/version.h, generated from the project's one version (cmake/version.h.in) and
# installed with these headers. Its own target in the build tree, so a version bump recompiles the
# two programs that print it, not everything that includes the format.
configure_file(${PROJECT_SOURCE_DIR}/cmake/version.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/include/canopy/format/version.h @ONLY)
add_library(canopy_version INTERFACE)
add_library(canopy::version ALIAS canopy_version)
target_include_directories(canopy_version INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>)
