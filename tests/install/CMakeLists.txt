# Building on canopy from outside its tree (label `install`): install this build into a temporary
# prefix, build the installed examples/external-plugin against it with find_package(canopy),
# write its manifest, check its program against the manifest and run it for a lap in `canopy sim`
# with the plugin loaded (DDS domain 200: the other DDS tests use 139-199). One test, because every step needs the
# one before; the script says which step failed.
add_test(NAME install/external-plugin
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/external_plugin_test.sh
                 ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work ${CMAKE_COMMAND}
                 ${CMAKE_CXX_COMPILER} ${PROJECT_VERSION} 200 ${CMAKE_INSTALL_LIBDIR})
# Three agents at --speed 5 after a compile: alone, like the other simulated runs.
set_tests_properties(install/external-plugin PROPERTIES LABELS "install" TIMEOUT 300 RUN_SERIAL TRUE)
