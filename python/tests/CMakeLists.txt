# The pytest suite, one ctest test per file, run by NAVMAP_TEST_PYTHON (run_pytest.cmake fails,
# never skips, when that interpreter or its numpy and pytest are missing).

# The segments of every scan of a log at full precision, for test_segment.py.
add_executable(navmap_python_segment_dump segment_dump.cpp)
target_link_libraries(navmap_python_segment_dump PRIVATE navmap::navmap navmap_warnings)

set(navmap_pytests test_segment test_mapper test_map test_log test_bags test_errors test_eval test_readme)
foreach(t IN LISTS navmap_pytests)
  add_test(NAME python_${t}
           COMMAND ${CMAKE_COMMAND}
                   -DPYTHON=${NAVMAP_TEST_PYTHON}
                   -DTEST_FILE=${CMAKE_CURRENT_SOURCE_DIR}/${t}.py
                   -DPACKAGE_DIR=${PROJECT_BINARY_DIR}/python
                   -DDATA_DIR=${PROJECT_SOURCE_DIR}/data
                   -DREADME=${PROJECT_SOURCE_DIR}/README.md
                   -DSEGMENT_TOOL=$<TARGET_FILE:navmap_segment>
                   -DREPLAY_TOOL=$<TARGET_FILE:navmap_replay>
                   -DDUMP_TOOL=$<TARGET_FILE:navmap_python_segment_dump>
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/${t}
                   -DBAG_DIR=${navmap_bag_dir}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_pytest.cmake)
endforeach()
# test_bags reads the bags that the bag_fixtures test writes (test/CMakeLists.txt).
if(TARGET bag_reader_test)
  set_tests_properties(python_test_bags PROPERTIES FIXTURES_REQUIRED bags)
endif()
