find_package(GTest REQUIRED)
include(GoogleTest)


# Test support: generators and metrics shared by the tests.
add_library(navmap_test_support INTERFACE)
target_include_directories(navmap_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(navmap_test_support INTERFACE
  NAVMAP_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  NAVMAP_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
  NAVMAP_SHARED_REPRO_DIR="${PROJECT_SOURCE_DIR}/../shared/repro"
  NAVMAP_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs"
  NAVMAP_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

function(navmap_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE navmap::navmap navmap_test_support navmap_warnings
                                        GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)
endfunction()

navmap_add_test(geometry_test geometry_test.cpp)
navmap_add_test(scan_test scan_test.cpp)
navmap_add_test(segmentation_test segmentation_test.cpp)
navmap_add_test(segmentation_property_test segmentation_property_test.cpp)
navmap_add_test(segmentation_accuracy_test segmentation_accuracy_test.cpp)
navmap_add_test(sim_test sim_test.cpp)
navmap_add_test(line_metrics_test line_metrics_test.cpp)
navmap_add_test(io_test io_test.cpp)
navmap_add_test(rawlog_reader_test rawlog_reader_test.cpp)
navmap_add_test(carmen_reader_test carmen_reader_test.cpp)
# Hostile rawlogs, generated from the shipped one; the framing of the rawlog reader's stream.
navmap_add_test(rawlog_hostile_test rawlog_hostile_test.cpp rawlog_framing_test.cpp)
target_include_directories(rawlog_hostile_test PRIVATE ${PROJECT_SOURCE_DIR}/src/io)
target_link_libraries(rawlog_hostile_test PRIVATE ZLIB::ZLIB)
if(NAVMAP_BUILD_APPS)
  target_compile_definitions(rawlog_hostile_test PRIVATE
    NAVMAP_SEGMENT_BIN="$<TARGET_FILE:navmap_segment>")
  add_dependencies(rawlog_hostile_test navmap_segment)
endif()
navmap_add_test(hostile_log_test hostile_log_test.cpp)
target_link_libraries(hostile_log_test PRIVATE ZLIB::ZLIB)
navmap_add_test(sensor_resolver_test sensor_resolver_test.cpp)
navmap_add_test(eval_test eval_test.cpp)
navmap_add_test(odometry_noise_test odometry_noise_test.cpp)
navmap_add_test(map_test map_test.cpp)
navmap_add_test(map_io_test map_io_test.cpp)
# The map's parts are private to the library: their functions are checked directly.
foreach(part merge corners evidence visibility)
  navmap_add_test(map_${part}_test map_${part}_test.cpp)
  target_include_directories(map_${part}_test PRIVATE ${PROJECT_SOURCE_DIR}/src/map)
endforeach()
navmap_add_test(hostile_mapper_test hostile_mapper_test.cpp)
navmap_add_test(map_json_limits_test map_json_limits_test.cpp)
navmap_add_test(params_test params_test.cpp)
navmap_add_test(matching_test matching_test.cpp corridor_test.cpp)
# The cost functions are private to the library: their Jacobians are checked directly.
target_include_directories(matching_test PRIVATE ${PROJECT_SOURCE_DIR}/src/matching)
target_link_libraries(matching_test PRIVATE Ceres::ceres)
navmap_add_test(replay_test replay_test.cpp)
navmap_add_test(incremental_mapper_test incremental_mapper_test.cpp)
navmap_add_test(loop_closure_test loop_closure_test.cpp)
navmap_add_test(correlative_search_test correlative_search_test.cpp)
navmap_add_test(lms2xx_test lms2xx_test.cpp)
navmap_add_test(lms2xx_faults_test lms2xx_faults_test.cpp)
navmap_add_test(clock_sync_test clock_sync_test.cpp)
navmap_add_test(live_odometry_test live_odometry_test.cpp)
navmap_add_test(live_tracker_test live_tracker_test.cpp)
navmap_add_test(stream_client_test stream_client_test.cpp)
target_link_libraries(stream_client_test PRIVATE navmap::asio)
# The README's example is a plain program (no GoogleTest), run as a test.
add_executable(readme_example_test readme_example_test.cpp)
target_link_libraries(readme_example_test PRIVATE navmap::navmap navmap_test_support)
add_test(NAME readme_example COMMAND readme_example_test)

# The README's C++ example is this file, verbatim.
add_test(NAME readme_example_in_readme
  COMMAND ${CMAKE_COMMAND} -DREADME=${PROJECT_SOURCE_DIR}/README.md
          -DEXAMPLE=${CMAKE_CURRENT_SOURCE_DIR}/readme_example_test.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_readme_example.cmake)

if(NAVMAP_BUILD_APPS)
  add_subdirectory(apps)
endif()

# A consumer project built against the installed package proves find_package(navmap) works.
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
          -DGENERATOR=${CMAKE_GENERATOR}
          "-DCXX_FLAGS=${CMAKE_CXX_FLAGS}"
          -DDATA=${PROJECT_SOURCE_DIR}/data/sena_telecom_one_loop.rawlog
          -DLIBEXECDIR=${CMAKE_INSTALL_LIBEXECDIR} -DSHARED=${BUILD_SHARED_LIBS}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 600)
navmap_add_test(live_test cola_test.cpp live_resync_test.cpp live_limits_test.cpp live_tools_test.cpp live_tools_serial_test.cpp live_hostile_tools_test.cpp cola_devices_test.cpp)
if(NAVMAP_BUILD_APPS)
  target_compile_definitions(live_test PRIVATE
    NAVMAP_LIVE_BIN="$<TARGET_FILE:navmap_live>"
    NAVMAP_EMULATOR_BIN="$<TARGET_FILE:navmap_scanner_emulator>"
    NAVMAP_REPLAY_BIN="$<TARGET_FILE:navmap_replay>")
  add_dependencies(live_test navmap_live navmap_scanner_emulator navmap_replay)
endif()

# ROS bags written by third-party writers (rosbags, mcap) in the Python test environment of
# scripts/install-deps, from the shipped rawlog and a simulated CARMEN log: the bag_fixtures
# test makes them before the tests that read them, and fails when the environment is missing.
add_executable(navmap_bag_fixture bags/bag_fixture.cpp)
target_link_libraries(navmap_bag_fixture PRIVATE navmap::navmap navmap_warnings)
add_test(NAME bag_fixtures COMMAND ${CMAKE_COMMAND} -DPYTHON=${NAVMAP_TEST_PYTHON}
         -DFIXTURE=$<TARGET_FILE:navmap_bag_fixture> -DDATA=${PROJECT_SOURCE_DIR}/data
         -DOUT=${navmap_bag_dir} -P ${CMAKE_CURRENT_SOURCE_DIR}/bags/make_fixtures.cmake)
set_tests_properties(bag_fixtures PROPERTIES FIXTURES_SETUP bags)
add_executable(bag_reader_test bag_reader_test.cpp)
target_link_libraries(bag_reader_test PRIVATE navmap::navmap navmap_test_support navmap_warnings
                                               GTest::gtest GTest::gtest_main)
target_compile_definitions(bag_reader_test PRIVATE NAVMAP_BAG_DIR="${navmap_bag_dir}")
gtest_discover_tests(bag_reader_test DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                     PROPERTIES FIXTURES_REQUIRED bags)
# evo (the trajectory tool people use) reads navmap_replay's TUM output of the simulated hall
# and scores it as navmap_eval does on the same pairs.
if(NAVMAP_BUILD_APPS)
  add_test(NAME evo_reads_navmap_trajectories
           COMMAND ${NAVMAP_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/evo/check_evo.py
                   $<TARGET_FILE:navmap_replay> $<TARGET_FILE:navmap_eval> ${navmap_bag_dir}/hall.log
                   ${navmap_bag_dir}/hall.log.truth.tum ${CMAKE_CURRENT_BINARY_DIR}/evo)
  set_tests_properties(evo_reads_navmap_trajectories PROPERTIES FIXTURES_REQUIRED bags)
endif()
# csail-corrected's keyframes scored against the manually checked relations of the full
# mit-csail log (bench/truth_relations): navmap as is at least as good as the GMapping reference
# it is judged against in bench/real_logs, and within 0.4 deg of local rotation. Skipped (77)
# without ../shared/data.
if(NAVMAP_BUILD_APPS)
  add_test(NAME truth_relations_csail
           COMMAND ${NAVMAP_TEST_PYTHON} ${PROJECT_SOURCE_DIR}/bench/truth_relations --check
                   --seeds 0 --build ${PROJECT_BINARY_DIR})
  set_tests_properties(truth_relations_csail PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
# navmap_live fed by the emulator gives navmap_replay's poses, within 5 mm (the telegrams'
# millimetres), on the shipped log and on every log of ../shared/data there is
# (bench/live_vs_replay --check; 25 s in Release with all nine).
if(NAVMAP_BUILD_APPS)
  add_test(NAME live_vs_replay_logs
           COMMAND ${NAVMAP_TEST_PYTHON} ${PROJECT_SOURCE_DIR}/bench/live_vs_replay --check
                   --build ${PROJECT_BINARY_DIR})
  set_tests_properties(live_vs_replay_logs PROPERTIES TIMEOUT 1200)
endif()
# ROS 2 storage (sqlite3, MCAP) on bags written by the third-party writers: the fixtures are
# made by test/bags/storage_fixtures.py with the Python of scripts/install-deps (rosbags, mcap).
set(navmap_bag_fixtures ${CMAKE_CURRENT_BINARY_DIR}/bag_fixtures)
add_test(NAME bag_storage_fixtures
  COMMAND sh -c "test -x \"$0\" || { echo \"$0: not found: run scripts/install-deps\" >&2; exit 1; }; exec \"$0\" \"$1\" \"$2\""
          ${NAVMAP_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/bags/storage_fixtures.py
          ${navmap_bag_fixtures})
set_tests_properties(bag_storage_fixtures PROPERTIES FIXTURES_SETUP bag_fixtures TIMEOUT 300)
# The tests of the storage (bag_storage_test.cpp and one file per damaged storage), all named
# bag_storage.<suite>.<test>.
function(navmap_add_bag_storage_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE navmap::navmap navmap_test_support navmap_warnings
                                        GTest::gtest GTest::gtest_main SQLite::SQLite3
                                        PkgConfig::navmap_zstd PkgConfig::navmap_lz4 BZip2::BZip2)
  target_compile_definitions(${name} PRIVATE NAVMAP_BAG_FIXTURES_DIR="${navmap_bag_fixtures}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src/io/bag)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60 TEST_PREFIX bag_storage.
                       PROPERTIES FIXTURES_REQUIRED bag_fixtures)
endfunction()
navmap_add_bag_storage_test(bag_storage_test)
navmap_add_bag_storage_test(mcap_storage_test)
navmap_add_bag_storage_test(sqlite_storage_test)
