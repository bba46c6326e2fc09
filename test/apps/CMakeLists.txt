# Command-line tests of navmap_segment: real runs on the embedded log, usage errors, corrupt
# input, --strict. Outputs go to the build tree.
set(seg $<TARGET_FILE:navmap_segment>)
set(log ${PROJECT_SOURCE_DIR}/data/sena_telecom_one_loop.rawlog)
set(out ${CMAKE_CURRENT_BINARY_DIR})

add_test(NAME navmap_segment_cli
  COMMAND ${CMAKE_COMMAND} -DTOOL=${seg} -DLOG=${log} -DOUT=${out}
          -DSHARED=${PROJECT_SOURCE_DIR}/../shared/data
          -P ${CMAKE_CURRENT_SOURCE_DIR}/navmap_segment_cli.cmake)
set_tests_properties(navmap_segment_cli PROPERTIES TIMEOUT 300)

add_test(NAME navmap_replay_cli
  COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:navmap_replay> -DLOG=${log} -DOUT=${out}
          -DSHARED=${PROJECT_SOURCE_DIR}/../shared/data
          -P ${CMAKE_CURRENT_SOURCE_DIR}/navmap_replay_cli.cmake)
set_tests_properties(navmap_replay_cli PROPERTIES TIMEOUT 600)

add_test(NAME hostile_logs_cli
  COMMAND ${CMAKE_COMMAND} -DREPLAY=$<TARGET_FILE:navmap_replay> -DSEGMENT=${seg}
          -DEVAL=$<TARGET_FILE:navmap_eval> -DOUT=${out}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/hostile_logs_cli.cmake)
set_tests_properties(hostile_logs_cli PROPERTIES TIMEOUT 60)

# LoadMap on one file, for the hostile inputs below and scripts/mutation-loop.
add_executable(load_map load_map.cpp)
target_link_libraries(load_map PRIVATE navmap::navmap navmap_warnings)

# Every hostile input of ../shared/repro gives its clean, named outcome (skipped without it).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(sanitized "")
if(CMAKE_CXX_FLAGS MATCHES "sanitize")
  set(sanitized --sanitized)
endif()
add_test(NAME shared_repro
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/shared_repro.py
          ${PROJECT_SOURCE_DIR}/../shared/repro ${CMAKE_BINARY_DIR}/apps
          $<TARGET_FILE:load_map> ${sanitized})
set_tests_properties(shared_repro PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)

# The tools on ROS bags (made by the bag_fixtures test, in test/CMakeLists.txt).
add_test(NAME bags_cli
  COMMAND ${CMAKE_COMMAND} -DREPLAY=$<TARGET_FILE:navmap_replay> -DSEGMENT=$<TARGET_FILE:navmap_segment>
          -DLOG=${PROJECT_SOURCE_DIR}/data/sena_telecom_one_loop.rawlog -DBAGS=${navmap_bag_dir}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR} -DPYTHON=${NAVMAP_TEST_PYTHON}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/bags_cli.cmake)
set_tests_properties(bags_cli PROPERTIES TIMEOUT 120 FIXTURES_REQUIRED bags)
