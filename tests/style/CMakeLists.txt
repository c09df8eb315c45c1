# Every C++ file git tracks is formatted with the repository's .clang-format.
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  add_test(NAME format/cpp
           COMMAND sh -c "git ls-files '*.cpp' '*.h' | xargs -r \"$1\" --dry-run --Werror"
                   sh ${CLANG_FORMAT}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(format/cpp PROPERTIES LABELS "fmt" TIMEOUT 120)
endif()

# The naming convention (.clang-tidy, docs/architecture.md "Naming") on every part: every
# translation unit of the product, its tests, benchmarks and examples, and their headers.
find_program(RUN_CLANG_TIDY NAMES run-clang-tidy run-clang-tidy-14 REQUIRED)
set(canopy_named_parts
    "${PROJECT_SOURCE_DIR}/(format|security|engine|transport|agent|compiler|sim|monitor|cli|tests|bench|examples)/")
add_test(NAME style/naming
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/naming.sh ${RUN_CLANG_TIDY} ${PROJECT_BINARY_DIR}
                 "${canopy_named_parts}")
set_tests_properties(style/naming PROPERTIES LABELS "fmt" TIMEOUT 900)
