# navmap_replay and navmap_segment on ROS bags (written by rosbags, test/bags/make_bags.py): the
# replay of the rawlog's bag writes the rawlog's trajectory; the bag flags; an ambiguous topic
# lists the bag's topics (exit 3); a truncated bag is summarised, and stops under --strict
# (exit 4); a missing or foreign file is named (exit 3).
include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)
set(TOOL ${REPLAY})

run(0 ${LOG} --no-progress --trajectory ${OUT}/bags_rawlog.tum)
foreach(kind ros1-lz4.bag ros2-mcap)
  run(0 ${BAGS}/sena-${kind} --no-progress --range-noise-m 0.01 --trajectory ${OUT}/bags_${kind}.tum)
  expect_in("${OUT_TEXT}" "scans from /scan, odometry from /odom")
  expect_in("${OUT_TEXT}" "frames: laser on base_link, odometry odom -> base_link")
  file(READ ${OUT}/bags_rawlog.tum a)
  file(READ ${OUT}/bags_${kind}.tum b)
  # Same poses (the stamps differ below 1 us: the bag holds them in ns).
  string(REGEX REPLACE "[0-9.]+ ([^\n]*)\n" "\\1\n" a "${a}")
  string(REGEX REPLACE "[0-9.]+ ([^\n]*)\n" "\\1\n" b "${b}")
  if(NOT a STREQUAL b)
    message(FATAL_ERROR "the trajectory of ${kind} differs from the rawlog's")
  endif()
endforeach()

run(3 ${BAGS}/hall-tf-ros1.bag --no-progress)
expect_in("${ERR_TEXT}" "2 sensor_msgs/LaserScan topics: choose one with --scan-topic")
expect_in("${ERR_TEXT}" "/scan_rear \\(sensor_msgs/LaserScan, 150 messages\\)")
run(0 ${BAGS}/hall-tf-ros1.bag --no-progress --scan-topic /scan_rear)
expect_in("${OUT_TEXT}" "scans from /scan_rear, odometry from /tf")
expect_in("${OUT_TEXT}" "topics not read: /scan \\(sensor_msgs/LaserScan, 150 messages\\)")
run(3 ${BAGS}/hall-tf-ros1.bag --no-progress --scan-topic /nope)
expect_in("${ERR_TEXT}" "--scan-topic /nope: no sensor_msgs/LaserScan topic of that name")
run(2 ${BAGS}/hall-tf-ros1.bag --scan-topic)

execute_process(COMMAND ${PYTHON} -c
                "import sys; d = open(sys.argv[1], 'rb').read(); open(sys.argv[2], 'wb').write(d[:len(d) // 2])"
                ${BAGS}/sena-ros1.bag ${OUT}/bags_cut.bag RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cannot write the truncated bag")
endif()
run(0 ${OUT}/bags_cut.bag --no-progress)
expect_in("${OUT_TEXT}" "the log ends inside a record \\(truncated\\)")
expect_in("${OUT_TEXT}" "bags_cut.bag: offset [0-9]+")
run(4 ${OUT}/bags_cut.bag --no-progress --strict)
expect_in("${ERR_TEXT}" "bags_cut.bag: offset [0-9]+")

run(3 ${OUT}/no_such.bag --no-progress)
expect_in("${ERR_TEXT}" "no_such.bag")

set(TOOL ${SEGMENT})
run(0 ${BAGS}/sena-ros2-sqlite3 --output ${OUT}/bags_segments.jsonl --no-progress)
expect_in("${OUT_TEXT}" "scans from /scan")
expect_lines(${OUT}/bags_segments.jsonl 225)
