# Every example checks cleanly: no errors and no warnings.
file(GLOB examples CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/*/*.task)
foreach(example ${examples})
  get_filename_component(name ${example} NAME_WE)
  add_test(NAME examples/${name}
           COMMAND sh -c "out=$($<TARGET_FILE:canopy> check --color=never \"$1\" 2>&1); status=$?; printf '%s' \"$out\"; [ $status -eq 0 ] && [ -z \"$out\" ]"
                   sh ${example})
  set_tests_properties(examples/${name} PROPERTIES LABELS "examples" TIMEOUT 30)
endforeach()
