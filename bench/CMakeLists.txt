find_package(benchmark REQUIRED)
add_executable(segment_bench segment_bench.cpp)
target_link_libraries(segment_bench PRIVATE navmap::navmap navmap_warnings benchmark::benchmark)
target_include_directories(segment_bench PRIVATE ${PROJECT_SOURCE_DIR}/test)
target_compile_definitions(segment_bench PRIVATE NAVMAP_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
                                                 NAVMAP_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

# CARMEN log -> MRPT rawlog with the log's own timestamps, for bench/compare_icp_slam.
add_executable(carmen_to_rawlog carmen_to_rawlog.cpp)
target_link_libraries(carmen_to_rawlog PRIVATE navmap::navmap navmap_warnings
                                               mrpt::obs mrpt::io mrpt::serialization mrpt::poses)

# The live path: CoLa parser -> successive segmenters -> IncrementalMapper (docs/benchmarks.md).
add_executable(live_bench live_bench.cpp)
target_link_libraries(live_bench PRIVATE navmap::navmap navmap_warnings benchmark::benchmark)
target_compile_definitions(live_bench PRIVATE NAVMAP_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
                                              NAVMAP_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")


# A corrected CARMEN log -> corrupted odometry, relations and reference, for bench/real_logs.
add_executable(corrupt_log corrupt_log.cpp)
target_link_libraries(corrupt_log PRIVATE navmap::navmap navmap_warnings ZLIB::ZLIB)
target_include_directories(corrupt_log PRIVATE ${PROJECT_SOURCE_DIR}/apps)

# Reading speed of logs and bags through OpenLog (bench/make_long_bag.py makes the bags).
add_executable(noise_profile noise_profile.cpp)
target_link_libraries(noise_profile PRIVATE navmap::navmap navmap_warnings)

add_executable(bag_read bag_read.cpp)
target_link_libraries(bag_read PRIVATE navmap::navmap navmap_warnings)

# IncrementalMapper on simulated worlds with exact truth: relations error against odometry's.
add_executable(sim_mapping sim_mapping.cpp)
target_link_libraries(sim_mapping PRIVATE navmap::navmap navmap_warnings)

# The correlative search: raster build and branch and bound (docs/benchmarks.md).
add_executable(search_bench search_bench.cpp)
target_link_libraries(search_bench PRIVATE navmap::navmap navmap_warnings benchmark::benchmark)
