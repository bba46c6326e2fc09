# libFuzzer targets (clang only: the `fuzz` preset). Each target is one file,
# fuzz/<name>.cpp, defining LLVMFuzzerTestOneInput on an in-memory entry point of one parser;
# scripts/fuzz builds and runs them all with their seed corpora (fuzz/seeds/<name>/).
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "NAVMAP_BUILD_FUZZERS needs clang (libFuzzer): use the `fuzz` preset")
endif()

function(navmap_add_fuzzer name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE navmap::navmap)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

navmap_add_fuzzer(segmenter_fuzzer segmenter_fuzzer.cpp)
navmap_add_fuzzer(carmen_fuzzer carmen_fuzzer.cpp)
navmap_add_fuzzer(tum_fuzzer tum_fuzzer.cpp)
navmap_add_fuzzer(relations_fuzzer relations_fuzzer.cpp)
navmap_add_fuzzer(config_fuzzer config_fuzzer.cpp)
target_include_directories(config_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/apps)  # the tools' keys
navmap_add_fuzzer(map_json_fuzzer map_json_fuzzer.cpp)
navmap_add_fuzzer(cola_a_fuzzer cola_a_fuzzer.cpp)
navmap_add_fuzzer(cola_b_fuzzer cola_b_fuzzer.cpp)
navmap_add_fuzzer(lms2xx_fuzzer lms2xx_fuzzer.cpp)
# The framing of the rawlog reader's stream, as the host decodes it (src/io/rawlog_framing.hpp).
# ROS 1 bags (fmemopen) and MCAP files in memory, decoded (ROS 1 serialisation, CDR) and
# resolved as OpenLog does.
navmap_add_fuzzer(bag_fuzzer bag_fuzzer.cpp)
navmap_add_fuzzer(rawlog_framing_fuzzer rawlog_framing_fuzzer.cpp)
target_include_directories(rawlog_framing_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/src/io)
# The MCAP reader of ROS 2 bags, from memory (src/io/bag/mcap_storage.hpp).
navmap_add_fuzzer(mcap_fuzzer mcap_fuzzer.cpp)
target_include_directories(mcap_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/src/io/bag)
# The metadata.yaml of ROS 2 bags, before and through yaml-cpp (src/io/bag/ros2_metadata.hpp).
navmap_add_fuzzer(ros2_metadata_fuzzer ros2_metadata_fuzzer.cpp)
target_include_directories(ros2_metadata_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/src/io/bag)
