# The standard library's .task modules are compiled into the canopy binary,
# so `import std.nav;` works wherever canopy runs.
file(GLOB_RECURSE stdlib_modules CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/std/*.task)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/stdlib_modules.cpp)
add_custom_command(
  OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUT=${embedded} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}
          "-DMODULES=${stdlib_modules}" -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${stdlib_modules} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "Embedding the standard library"
  VERBATIM)
add_library(canopy_stdlib_modules STATIC ${embedded})
target_include_directories(canopy_stdlib_modules PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_stdlib_modules PRIVATE canopy::warnings)
set_target_properties(canopy_stdlib_modules PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(canopy::stdlib_modules ALIAS canopy_stdlib_modules)

