# Fails unless README.md contains EXAMPLE verbatim (so the README's C++ example is the code
# that the readme_example_test compiles and runs).
file(READ "${README}" readme)
file(READ "${EXAMPLE}" example)
string(FIND "${readme}" "${example}" pos)
if(pos EQUAL -1)
  message(FATAL_ERROR "README.md does not contain ${EXAMPLE} verbatim; update the README's C++ example")
endif()
