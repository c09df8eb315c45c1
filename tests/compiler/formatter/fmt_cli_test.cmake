# Drives `canopy fmt` as a user would. Run with -DCANOPY=<binary> -DWORK=<dir>.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(messy "tree T(){A();}\n")
set(tidy "tree T() {\n  A();\n}\n")
file(WRITE ${WORK}/messy.task "${messy}")
file(WRITE ${WORK}/tidy.task "${tidy}")
file(WRITE ${WORK}/broken.task "tree T( {\n")

function(expect what status_want)
  if(NOT "${status}" STREQUAL "${status_want}")
    message(FATAL_ERROR "${what}: exit status ${status}, expected ${status_want}\n${out}\n${err}")
  endif()
endfunction()
function(expect_file path content)
  file(READ ${path} actual)
  if(NOT actual STREQUAL content)
    message(FATAL_ERROR "${path} is\n${actual}\nexpected\n${content}")
  endif()
endfunction()

execute_process(COMMAND ${CANOPY} fmt --check ${WORK}/messy.task ${WORK}/tidy.task
                RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
expect("--check on a messy file" 1)
if(NOT out STREQUAL "${WORK}/messy.task\n")
  message(FATAL_ERROR "--check should list only the messy file, printed:\n${out}")
endif()
expect_file(${WORK}/messy.task "${messy}")

execute_process(COMMAND ${CANOPY} fmt --check ${WORK}/tidy.task
                RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
expect("--check on a formatted file" 0)

execute_process(COMMAND ${CANOPY} fmt ${WORK}/messy.task
                RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
expect("fmt rewrites" 0)
expect_file(${WORK}/messy.task "${tidy}")

execute_process(COMMAND ${CANOPY} fmt - INPUT_FILE ${WORK}/broken.task
                RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
expect("stdin with a syntax error" 1)

execute_process(COMMAND ${CANOPY} fmt --color=never ${WORK}/broken.task
                RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
expect("a file with a syntax error" 1)
if(NOT err MATCHES "broken.task:1:[0-9]+: error\\[E[0-9]+\\]")
  message(FATAL_ERROR "expected a rendered diagnostic, got:\n${err}")
endif()
expect_file(${WORK}/broken.task "tree T( {\n")

file(WRITE ${WORK}/in.task "${messy}")
execute_process(COMMAND ${CANOPY} fmt - INPUT_FILE ${WORK}/in.task
                RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
expect("stdin" 0)
if(NOT out STREQUAL tidy)
  message(FATAL_ERROR "stdin formatted to\n${out}")
endif()

execute_process(COMMAND ${CANOPY} fmt ${WORK}/missing.task
                RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
expect("a missing file" 2)
