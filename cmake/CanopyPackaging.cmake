# `cpack -G DEB` in the build folder: canopy_VERSION_ARCH.deb (the programs, libraries, simulator
# plugin, examples and docs) and canopy-dev_VERSION_ARCH.deb (headers, link names, the CMake and
# pkg-config packages), from the components of cmake/CanopyInstall.cmake. The runtime
# dependencies are computed by dpkg-shlibdeps from the binaries, not listed here.
set(CPACK_PACKAGE_NAME canopy)
set(CPACK_PACKAGE_VENDOR canopy)
set(CPACK_PACKAGE_CONTACT "canopy maintainers <canopy@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_COMPONENTS_ALL runtime dev)
set(CPACK_STRIP_FILES ON)

set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION devel)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# dpkg-shlibdeps finds canopy's own libraries in the package itself (through the binaries'
# $ORIGIN RUNPATH); the shlibs file lets other packages depend on them.
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME canopy)
# CPack puts the summary on the first line; these are the lines below it.
set(CPACK_DEBIAN_RUNTIME_DESCRIPTION "The canopy compiler and tools, canopy-agent, the runtime libraries, the
simulator's nav plugin, the patrol example and the documentation.")
set(CPACK_DEBIAN_DEV_PACKAGE_NAME canopy-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
# Build dependencies of a plugin, which no binary of this package records: the canopy that the
# headers describe, fmt (canopy::format links it publicly) and a C++20 compiler.
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS "canopy (= ${PROJECT_VERSION}), libfmt-dev, g++ (>= 4:12)")
set(CPACK_DEBIAN_DEV_DESCRIPTION "canopy's node contract for a robot's own C++ nodes: headers, the CMake
package (find_package(canopy), canopy_add_node_plugin) and the pkg-config file for building node
plugins outside canopy's tree.")
include(CPack)
