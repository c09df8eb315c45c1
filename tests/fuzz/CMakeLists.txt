# The fuzzers (CANOPY_FUZZ=ON, clang only; run them with run.sh): the front end on .task
# text, the runtime's tree reader and engine on .tree text, the manifest reader on manifest.json; and, in every build, a regression
# test over the inputs the front end once broke on.
if(CANOPY_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CANOPY_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  # ANTLR 4.9's umbrella header pulls in misc/InterpreterDataReader.h, which
  # clang rejects (a user-provided constructor default-initializes a
  # dfa::Vocabulary whose default constructor is deleted; gcc lets it pass).
  # Canopy never uses it, so the fuzz build sees a copy of the umbrella
  # header without that one include, ahead of the installed one.
  find_package(antlr4-runtime 4.9 REQUIRED CONFIG)
  set(antlr_shadow ${CMAKE_CURRENT_BINARY_DIR}/antlr4-for-clang)
  file(READ ${ANTLR4_INCLUDE_DIR}/antlr4-runtime.h umbrella)
  string(REPLACE "#include \"misc/InterpreterDataReader.h\"" "" umbrella "${umbrella}")
  file(WRITE ${antlr_shadow}/antlr4-runtime.h "${umbrella}")
  target_include_directories(canopy_grammar SYSTEM BEFORE PUBLIC ${antlr_shadow})

  add_executable(frontend_fuzzer frontend_fuzzer.cpp)
  target_compile_options(frontend_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(frontend_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(frontend_fuzzer PRIVATE canopy::compiler canopy::warnings)

  add_executable(tree_fuzzer tree_fuzzer.cpp)
  target_compile_options(tree_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(tree_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(tree_fuzzer PRIVATE canopy::engine canopy::engine_testing canopy::transport
                                            canopy::warnings)

  add_executable(manifest_fuzzer manifest_fuzzer.cpp)
  target_compile_options(manifest_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(manifest_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(manifest_fuzzer PRIVATE canopy::engine canopy::warnings)
endif()

if(TARGET canopy)
  add_test(NAME fuzz.regressions
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_regressions.sh $<TARGET_FILE:canopy>
                   ${CMAKE_CURRENT_SOURCE_DIR}/regressions)
  set_tests_properties(fuzz.regressions PROPERTIES LABELS "fuzz;hostile" TIMEOUT 120)
endif()
