# Every example checks cleanly: no errors and no warnings.
file(GLOB examples CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/*/*.task)
foreach(example ${examples})
  get_filename_component(name ${example} NAME_WE)
  add_test(NAME examples/${name}
           COMMAND sh -c "out=$($<TARGET_FILE:canopy> check --color=never \"$1\" 2>&1); status=$?; printf '%s' \"$out\"; [ $status -eq 0 ] && [ -z \"$out\" ]"
                   sh ${example})
  set_tests_properties(examples/${name} PROPERTIES LABELS "examples" TIMEOUT 30)
endforeach()

# `--nodes FILE` takes one file per use (repeat it for more), so the program's path after it is
# the program, whatever options follow: check, compile and graph share the option with sim.
set(manifest ${CMAKE_CURRENT_BINARY_DIR}/warehouse_nodes.json)
set(program ${PROJECT_SOURCE_DIR}/examples/user-nodes/programs/warehouse.task)
add_test(NAME examples/nodes-option-takes-one-file
         COMMAND sh -c [=[
set -e
"$1" nodes "$2" -o "$3"
"$1" check --nodes "$3" "$4" --diagnostics=json --color=never
"$1" compile --nodes "$3" "$4" -o bundle
test -f bundle/manifest.json
"$1" compile --nodes "$3" --emit=btcpp-xml "$4" -o xml
test -f xml/p1.xml
"$1" check --nodes "$3" --nodes "$3" "$4" --color=never 2>&1 | grep -q 'E0101'
"$1" sim --nodes "$3" --plugin "$2" --plugin "$2" "$4" --world none.yaml 2>&1 | grep -q 'no world file'
]=] sh $<TARGET_FILE:canopy> $<TARGET_FILE:warehouse_nodes> ${manifest} ${program}
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(examples/nodes-option-takes-one-file PROPERTIES LABELS "examples" TIMEOUT 30)
