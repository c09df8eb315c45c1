# What `cmake --install` and the .deb put on a machine (README "Your own robot's nodes"): the two
# programs, the runtime libraries, the simulator's plugin, the node contract's headers, the CMake
# and pkg-config packages, the patrol example and its maps, and the docs. Nothing of the compiler's
# internals: its libraries are static and linked into `canopy`.
#
# Components: `runtime` (the programs, libraries and examples: the `canopy` package) and `dev`
# (headers, the libraries' link names, the CMake and pkg-config files: `canopy-dev`).
include(CMakePackageConfigHelpers)

# `canopy sim` finds the simulator's plugin in ../lib/canopy beside the `canopy` binary
# (cli/sim_command.cpp, findBeside), so it is lib/canopy whatever CMAKE_INSTALL_LIBDIR is.
set(CANOPY_INSTALL_PLUGINDIR lib/canopy)
set(CANOPY_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/canopy)
set(CANOPY_INSTALL_EXAMPLESDIR ${CMAKE_INSTALL_DATADIR}/canopy/examples)

# Every installed binary finds the libraries relative to itself, so the tree can be installed under
# any prefix (the install test uses a temporary one) and still run.
file(RELATIVE_PATH bin_to_lib /${CMAKE_INSTALL_BINDIR} /${CMAKE_INSTALL_LIBDIR})
file(RELATIVE_PATH plugin_to_lib /${CANOPY_INSTALL_PLUGINDIR} /${CMAKE_INSTALL_LIBDIR})
set_target_properties(canopy canopy-agent PROPERTIES INSTALL_RPATH "$ORIGIN/${bin_to_lib}")
set_target_properties(canopy_nav_sim PROPERTIES INSTALL_RPATH "$ORIGIN/${plugin_to_lib}")

# The shared libraries carry the version in their SONAME. Before 1.0 every minor release may
# change the ABI, so the SONAME is MAJOR.MINOR (libcanopy_engine.so.0.2): a plugin built against
# 0.2 refuses to load into 0.3 instead of crashing in it.
set_target_properties(canopy_format canopy_engine canopy_transport canopy_dds PROPERTIES
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  INSTALL_RPATH "$ORIGIN")
set_target_properties(canopy_format PROPERTIES EXPORT_NAME format)
set_target_properties(canopy_engine PROPERTIES EXPORT_NAME engine)
set_target_properties(canopy PROPERTIES EXPORT_NAME canopy)

install(TARGETS canopy canopy-agent
  EXPORT canopyTargets
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
# format and engine are what a plugin links; transport and dds only run (the agent and the nav
# plugin need them), so they have no link name and no headers.
install(TARGETS canopy_format canopy_engine
  EXPORT canopyTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime NAMELINK_COMPONENT dev
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS canopy_transport canopy_dds
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime NAMELINK_SKIP)
install(TARGETS canopy_nav_sim
  LIBRARY DESTINATION ${CANOPY_INSTALL_PLUGINDIR} COMPONENT runtime)

# The node contract (docs/architecture.md: user_node, registry, host_context, clock, blackboard)
# and exactly the headers it includes. tests/install checks this list is closed: a plugin
# compiles against the installed headers alone.
install(FILES
    ${PROJECT_SOURCE_DIR}/engine/include/canopy/engine/blackboard.h
    ${PROJECT_SOURCE_DIR}/engine/include/canopy/engine/clock.h
    ${PROJECT_SOURCE_DIR}/engine/include/canopy/engine/host_context.h
    ${PROJECT_SOURCE_DIR}/engine/include/canopy/engine/registry.h
    ${PROJECT_SOURCE_DIR}/engine/include/canopy/engine/user_node.h
    ${PROJECT_SOURCE_DIR}/engine/include/canopy/engine/vocabulary.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/canopy/engine COMPONENT dev)
install(FILES
    ${PROJECT_SOURCE_DIR}/format/include/canopy/format/expression.h
    ${PROJECT_SOURCE_DIR}/format/include/canopy/format/instructions.def
    ${PROJECT_SOURCE_DIR}/format/include/canopy/format/node_kind.h
    ${PROJECT_SOURCE_DIR}/format/include/canopy/format/node_manifest.h
    ${PROJECT_SOURCE_DIR}/format/include/canopy/format/status.h
    ${PROJECT_SOURCE_DIR}/format/include/canopy/format/tree_spec.h
    ${PROJECT_SOURCE_DIR}/format/include/canopy/format/value.h
    ${PROJECT_BINARY_DIR}/format/include/canopy/format/version.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/canopy/format COMPONENT dev)

# The CMake package: find_package(canopy 0.2) gives canopy::engine, canopy::format, the program
# canopy::canopy and canopy_add_node_plugin().
install(EXPORT canopyTargets
  NAMESPACE canopy::
  DESTINATION ${CANOPY_INSTALL_CMAKEDIR} COMPONENT dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/canopyConfig.cmake.in
  ${PROJECT_BINARY_DIR}/canopyConfig.cmake
  INSTALL_DESTINATION ${CANOPY_INSTALL_CMAKEDIR}
  PATH_VARS CANOPY_INSTALL_EXAMPLESDIR)
# 0.x: a minor release may break the API and the ABI (see the SONAME above), so 0.2 accepts any
# 0.2.z and nothing else; from 1.0 on this becomes SameMajorVersion.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/canopyConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES
    ${PROJECT_BINARY_DIR}/canopyConfig.cmake
    ${PROJECT_BINARY_DIR}/canopyConfigVersion.cmake
    ${PROJECT_SOURCE_DIR}/cmake/CanopyNodePlugin.cmake
  DESTINATION ${CANOPY_INSTALL_CMAKEDIR} COMPONENT dev)

# pkg-config, for builds without CMake: `pkg-config --cflags --libs canopy`.
file(RELATIVE_PATH CANOPY_PC_TO_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
configure_file(${PROJECT_SOURCE_DIR}/cmake/canopy.pc.in ${PROJECT_BINARY_DIR}/canopy.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/canopy.pc
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT dev)

# What `canopy sim` needs to run the installed patrol (its world names ../maps/lab.yaml); then,
# with the headers, the out-of-tree plugin project a robot's own nodes can start from.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/patrol ${PROJECT_SOURCE_DIR}/examples/maps
  DESTINATION ${CANOPY_INSTALL_EXAMPLESDIR} COMPONENT runtime
  PATTERN "*.py" EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/external-plugin
  DESTINATION ${CANOPY_INSTALL_EXAMPLESDIR} COMPONENT dev)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/
  DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)
