# Helpers of the command-line tests: run TOOL with arguments and check its exit code, then look
# for patterns in what it printed (OUT_TEXT, ERR_TEXT).

function(run expected_rc)
  execute_process(COMMAND ${TOOL} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL expected_rc)
    message(FATAL_ERROR "${TOOL} ${ARGN}: exit ${rc}, expected ${expected_rc}\n${out}\n${err}")
  endif()
  set(OUT_TEXT "${out}" PARENT_SCOPE)
  set(ERR_TEXT "${err}" PARENT_SCOPE)
endfunction()

function(expect_in text pattern)
  string(REGEX MATCH "${pattern}" found "${text}")
  if(NOT found)
    message(FATAL_ERROR "expected /${pattern}/ in:\n${text}")
  endif()
endfunction()

# Fails unless FILE has exactly N lines.
function(expect_lines file n)
  file(STRINGS ${file} lines)
  list(LENGTH lines count)
  if(NOT count EQUAL n)
    message(FATAL_ERROR "${file} has ${count} lines, expected ${n}")
  endif()
endfunction()
