# Every C++ file git tracks is formatted with the repository's .clang-format.
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  add_test(NAME format/cpp
           COMMAND sh -c "git ls-files '*.cpp' '*.h' | xargs -r \"$1\" --dry-run --Werror"
                   sh ${CLANG_FORMAT}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(format/cpp PROPERTIES LABELS "fmt" TIMEOUT 120)
endif()
