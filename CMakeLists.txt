cmake_minimum_required(VERSION 3.22)
project(navmap VERSION 0.1.0 DESCRIPTION "2D laser scan segmentation and polygonal navigation maps"
        LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(NAVMAP_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(NAVMAP_BUILD_APPS "Build the command-line tools" ON)
option(NAVMAP_BUILD_BENCH "Build the Google Benchmark programs" OFF)
option(NAVMAP_BUILD_FUZZERS "Build the libFuzzer targets (clang; the fuzz preset)" OFF)
option(BUILD_SHARED_LIBS "Build navmap as a shared library" ON)

# The Python test environment that scripts/install-deps makes (rosbags and mcap write the test
# bags, evo reads navmap's trajectories, numpy and pytest run the bindings' tests); the Python
# bindings are built for it.
set(NAVMAP_TEST_PYTHON "${PROJECT_SOURCE_DIR}/build/venv/bin/python" CACHE FILEPATH
    "The Python of the test environment (scripts/install-deps)")
# Where the bag_fixtures test (test/CMakeLists.txt) writes the test bags, with that Python.
set(navmap_bag_dir ${PROJECT_BINARY_DIR}/test/bags)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(ZLIB REQUIRED)
find_package(mrpt-obs REQUIRED)
find_package(mrpt-io REQUIRED)
find_package(mrpt-serialization REQUIRED)
find_package(mrpt-poses REQUIRED)
# Boost.Asio (header-only) for navmap::asio and the live tools; the library itself (parsers,
# tracker) does not need it.
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
# ROS bags: bz2 and lz4 chunks (ROS 1), zstd and lz4 chunks (MCAP), sqlite3 storage and
# metadata.yaml (ROS 2).
find_package(BZip2 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(navmap_lz4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(navmap_zstd REQUIRED IMPORTED_TARGET libzstd)

# Warnings for our own targets only.
add_library(navmap_warnings INTERFACE)
target_compile_options(navmap_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion>)

add_library(navmap
  src/io/log_reader.cpp
  src/io/carmen_reader.cpp
  src/io/text_input.cpp
  src/io/sensor_resolver.cpp
  src/io/bag/bag_reader.cpp
  src/io/bag/decompress.cpp
  src/io/bag/ros1_bag.cpp
  src/io/bag/ros_messages.cpp
  src/io/bag/mcap_storage.cpp
  src/io/bag/sqlite_storage.cpp
  src/io/bag/ros2_metadata.cpp
  src/io/bag/ros2_bag.cpp
  src/sim/simulator.cpp
  src/sim/world.cpp
  src/eval/trajectory.cpp
  src/eval/relations.cpp
  src/eval/odometry_noise.cpp
  src/eval/reference_relations.cpp
  src/matching/correlative_search.cpp
  src/matching/correlator.cpp
  src/matching/incremental_mapper.cpp
  src/matching/loop_closure.cpp
  src/matching/mapper_search.cpp
  src/map/nav_map.cpp
  src/map/merge.cpp
  src/map/corners.cpp
  src/map/evidence.cpp
  src/map/visibility.cpp
  src/map/json.cpp
  src/map/json_reader.cpp
  src/map/map_json.cpp
  src/map/map_json_read.cpp
  src/map/map_io.cpp
  src/io/svg.cpp
  src/params/config.cpp
  src/live/cola_parser.cpp
  src/live/lmd_decoder.cpp
  src/live/cola_encoder.cpp
  src/live/lms2xx_parser.cpp
  src/live/lms2xx_encoder.cpp
  src/live/odometry.cpp
  src/live/sick_devices.cpp
  src/live/live_tracker.cpp
)
add_library(navmap::navmap ALIAS navmap)
target_compile_features(navmap PUBLIC cxx_std_17)
target_include_directories(navmap PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(navmap
  PUBLIC Eigen3::Eigen
  PRIVATE $<BUILD_INTERFACE:navmap_warnings> Ceres::ceres ZLIB::ZLIB BZip2::BZip2
          SQLite::SQLite3 yaml-cpp PkgConfig::navmap_lz4 PkgConfig::navmap_zstd)
# MRPT rawlogs are read by navmap_rawlog_reader, a program libnavmap starts for each rawlog
# (src/io/rawlog_reader.cpp): MRPT's deserialiser can crash or allocate gigabytes on a bad file,
# and must not do it in the host process. libnavmap itself does not link MRPT.
target_sources(navmap PRIVATE src/io/rawlog_reader.cpp src/io/rawlog_framing.cpp
                              src/io/child_process.cpp)
target_link_libraries(navmap PRIVATE ${CMAKE_DL_LIBS})
file(RELATIVE_PATH navmap_libexec_from_libdir ${CMAKE_INSTALL_FULL_LIBDIR}
     ${CMAKE_INSTALL_FULL_LIBEXECDIR})
file(RELATIVE_PATH navmap_libexec_from_bindir ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_FULL_LIBEXECDIR})
set_source_files_properties(src/io/child_process.cpp PROPERTIES COMPILE_DEFINITIONS
  "NAVMAP_LIBEXEC_FROM_LIBDIR=\"${navmap_libexec_from_libdir}\";NAVMAP_LIBEXEC_FROM_BINDIR=\"${navmap_libexec_from_bindir}\";NAVMAP_BUILD_RAWLOG_READER=\"${PROJECT_BINARY_DIR}/navmap_rawlog_reader\";NAVMAP_INSTALL_RAWLOG_READER=\"${CMAKE_INSTALL_FULL_LIBEXECDIR}/navmap/navmap_rawlog_reader\"")
add_executable(navmap_rawlog_reader src/io/rawlog_reader_main.cpp src/io/mrpt_supervisor.cpp
                                    src/io/mrpt_reader.cpp
                                    src/io/mrpt_scan.cpp src/io/mrpt_header.cpp
                                    src/io/mrpt_input.cpp
                                    src/io/rawlog_framing.cpp)
target_include_directories(navmap_rawlog_reader PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(navmap_rawlog_reader PRIVATE navmap_warnings Eigen3::Eigen ZLIB::ZLIB
                      mrpt::obs mrpt::io mrpt::serialization mrpt::poses)
# Next to libnavmap in the build tree, where libnavmap looks first.
set_target_properties(navmap_rawlog_reader PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# Whatever links navmap may read a rawlog: build the reader with it.
add_dependencies(navmap navmap_rawlog_reader)
# Calls inside the shared library bind directly (no PLT round trip, and they can be inlined).
target_compile_options(navmap PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-semantic-interposition>)
set_target_properties(navmap PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                                        EXPORT_NAME navmap)

# navmap::asio: the header-only Boost.Asio clients of include/navmap/live/stream_client.hpp.
add_library(navmap_asio INTERFACE)
add_library(navmap::asio ALIAS navmap_asio)
target_link_libraries(navmap_asio INTERFACE navmap Boost::boost Threads::Threads)
set_target_properties(navmap_asio PROPERTIES EXPORT_NAME asio)

if(NAVMAP_BUILD_APPS)
  add_subdirectory(apps)
endif()

if(NAVMAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()

if(NAVMAP_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

if(NAVMAP_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# The Python bindings (NAVMAP_BUILD_PYTHON, python/CMakeLists.txt).
add_subdirectory(python)

# Install and export: find_package(navmap) + target_link_libraries(app navmap::navmap).
install(TARGETS navmap navmap_asio EXPORT navmapTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS navmap_rawlog_reader RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/navmap)
install(DIRECTORY include/navmap DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT navmapTargets NAMESPACE navmap:: FILE navmapTargets.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/navmap)
configure_package_config_file(cmake/navmapConfig.cmake.in
  ${PROJECT_BINARY_DIR}/navmapConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/navmap)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/navmapConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/navmapConfig.cmake ${PROJECT_BINARY_DIR}/navmapConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/navmap)
