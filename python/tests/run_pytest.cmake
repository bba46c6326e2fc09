# Runs one file of the pytest suite: cmake -DPYTHON=... -DTEST_FILE=... -DPACKAGE_DIR=...
# -DDATA_DIR=... -DREADME=... -DSEGMENT_TOOL=... -DREPLAY_TOOL=... -DDUMP_TOOL=... -DWORK_DIR=...
# -P run_pytest.cmake. A missing interpreter, numpy or pytest is a failure, never a skip.
if(NOT EXISTS "${PYTHON}")
  message(FATAL_ERROR "no Python interpreter at ${PYTHON} (NAVMAP_TEST_PYTHON): run "
                      "scripts/install-deps, which makes the test venv build/venv, or configure "
                      "with -DNAVMAP_TEST_PYTHON=/path/to/python")
endif()
execute_process(COMMAND "${PYTHON}" -c "import numpy, pytest"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${PYTHON} lacks numpy or pytest: run scripts/install-deps\n${err}")
endif()
set(ENV{PYTHONPATH} "${PACKAGE_DIR}")
set(ENV{NAVMAP_DATA_DIR} "${DATA_DIR}")
set(ENV{NAVMAP_README} "${README}")
set(ENV{NAVMAP_SEGMENT_TOOL} "${SEGMENT_TOOL}")
set(ENV{NAVMAP_REPLAY_TOOL} "${REPLAY_TOOL}")
set(ENV{NAVMAP_SEGMENT_DUMP} "${DUMP_TOOL}")
set(ENV{NAVMAP_BAG_DIR} "${BAG_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
execute_process(COMMAND "${PYTHON}" -m pytest -q -rs -p no:cacheprovider
                        "--basetemp=${WORK_DIR}/tmp" "${TEST_FILE}"
                WORKING_DIRECTORY "${WORK_DIR}"
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pytest ${TEST_FILE} failed (exit ${rc})")
endif()
