# Writes the ROS bag fixtures: a simulated CARMEN log, the scans of it and of the shipped
# rawlog as navmap reads them, and from those the bags, by third-party writers (make_bags.py,
# in the Python test environment of scripts/install-deps).
#   cmake -DPYTHON=... -DFIXTURE=navmap_bag_fixture -DDATA=data/ -DOUT=dir -P make_fixtures.cmake
if(NOT EXISTS "${PYTHON}")
  message(FATAL_ERROR "the Python test environment ${PYTHON} is missing: run scripts/install-deps")
endif()
file(MAKE_DIRECTORY "${OUT}")
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}")
  endif()
endfunction()
get_filename_component(here "${CMAKE_CURRENT_LIST_FILE}" DIRECTORY)
run("${FIXTURE}" simulate "${OUT}/hall.log")
run("${FIXTURE}" dump "${OUT}/hall.log" "${OUT}/hall.jsonl")
run("${FIXTURE}" dump "${DATA}/sena_telecom_one_loop.rawlog" "${OUT}/sena.jsonl")
run("${PYTHON}" "${here}/make_bags.py" "${OUT}/sena.jsonl" "${OUT}/sena")
run("${PYTHON}" "${here}/make_bags.py" "${OUT}/hall.jsonl" "${OUT}/hall")
run("${PYTHON}" "${here}/make_bags.py" "${OUT}/hall.jsonl" "${OUT}/hall-tf" --odom tf --extra-scan-topic)
run("${PYTHON}" "${here}/make_bags.py" "${OUT}/hall.jsonl" "${OUT}/hall-lead" --odom-lead 0.03)
