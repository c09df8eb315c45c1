# Every C++ file git tracks is formatted with the repository's .clang-format.
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  add_test(NAME format/cpp
           COMMAND sh -c "git ls-files '*.cpp' '*.h' | xargs -r \"$1\" --dry-run --Werror"
                   sh ${CLANG_FORMAT}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(format/cpp PROPERTIES LABELS "fmt" TIMEOUT 120)
endif()

# The naming convention (.clang-tidy, docs/architecture.md "Naming") on the parts that follow it
# already: every translation unit of format, engine, transport and agent, and the headers of
# those parts. The compiler, sim and cli join this list when they are swept.
find_program(RUN_CLANG_TIDY NAMES run-clang-tidy run-clang-tidy-14 REQUIRED)
set(canopy_named_parts "${PROJECT_SOURCE_DIR}/(format|engine|transport|agent)/")
add_test(NAME style/naming
         COMMAND ${RUN_CLANG_TIDY} -p ${PROJECT_BINARY_DIR} -j 2 -quiet
                 -extra-arg=-Wno-unknown-warning-option
                 "-header-filter=^${canopy_named_parts}" "^${canopy_named_parts}")
set_tests_properties(style/naming PROPERTIES LABELS "fmt" TIMEOUT 600)
