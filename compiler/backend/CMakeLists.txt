# canopy::backend — split program -> runtime TreeSpecs -> a bundle directory.
# Depends on the compiler and the runtime (neither depends on DDS or OMPL).
add_library(canopy_backend STATIC
  src/expression_lowering.cpp
  src/tree_lowering.cpp
  src/bundle_writer.cpp
)
add_library(canopy::backend ALIAS canopy_backend)
target_include_directories(canopy_backend PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_backend PUBLIC canopy::compiler canopy::runtime
  PRIVATE canopy::warnings canopy::stdlib_modules)
target_compile_definitions(canopy_backend PRIVATE CANOPY_VERSION="${PROJECT_VERSION}")
