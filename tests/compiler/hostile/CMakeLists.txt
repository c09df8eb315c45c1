# Hostile input: `canopy check` on generated garbage, invalid UTF-8, 10 MB
# lines and 100,000-deep nesting must answer with a diagnostic (or an I/O
# error) within 2 s, never a crash, a hang or a flood. `ctest -L hostile`.
add_executable(hostile_check hostile_check.cpp)
target_link_libraries(hostile_check PRIVATE canopy::warnings)

set(hostile_cases
  empty-file
  garbage-bytes
  garbage-ascii-with-nul
  utf8-stray-continuation
  utf8-overlong-slash
  utf8-overlong-3-byte
  utf8-surrogate
  utf8-past-u10ffff
  utf8-truncated-at-eof
  line-10mb-identifier
  line-10mb-sum
  line-10mb-member-chain
  line-10mb-string-literal
  line-10mb-unterminated-string
  line-10mb-unterminated-comment
  line-10mb-comment-openers
  sum-5m-operators-over-lines
  nest-100k-braces
  nest-100k-parens
  nest-100k-brackets
  nest-100k-minus
  nest-100k-bang
  nest-100k-invert
  else-if-100k-branches
  else-if-lattice-200x200
  import-dev-zero
  check-dev-zero
  missing-file
  directory
)

foreach(case IN LISTS hostile_cases)
  add_test(NAME hostile.${case}
           COMMAND hostile_check $<TARGET_FILE:canopy> ${case} ${CMAKE_CURRENT_BINARY_DIR}/inputs
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  # The harness kills a hung compiler after 10 s; ctest's limit is the backstop.
  set_tests_properties(hostile.${case} PROPERTIES LABELS hostile TIMEOUT 60)
endforeach()

