# The tools on hostile text logs and trajectories (issue 10), each written here: a record beyond
# navmap/limits.hpp is skipped with file:line and its reason (exit 4 under --strict), the good
# records around it are kept, nothing hangs, and nothing but the tool's own messages reaches
# stderr (no Ceres/glog output).

include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)

# A FLASER line of N readings of R at stamp S (odometry O).
function(flaser var n r s)
  set(o "1 2 0.5")
  if(ARGC GREATER 4)
    set(o "${ARGV4}")
  endif()
  string(REPEAT " ${r}" ${n} readings)
  set(${var} "FLASER ${n}${readings} 1 2 0.5 ${o} ${s} host ${s}\n" PARENT_SCOPE)
endfunction()

# 20 good scans of a wall that varies from beam to beam (a constant reading is a no-return code).
set(good "")
foreach(i RANGE 1 20)
  set(readings "")
  foreach(b RANGE 1 90)
    math(EXPR v "(${i} * 7 + ${b} * 13) % 800 + 100")
    string(APPEND readings " 2.${v}")
  endforeach()
  string(APPEND good "FLASER 90${readings} 1 2 0.5 1 2 0.5 ${i}.5 host ${i}.5\n")
endforeach()

set(TOOL ${REPLAY})

# 1. A scan without readings (the emulator used to stop on it), a NaN and an infinite stamp.
flaser(nan_stamp 90 2.5 nan)
flaser(inf_stamp 90 2.5 1e999)
file(WRITE ${OUT}/hostile_records.log
     "${good}FLASER 0 1 2 0.5 1 2 0.5 30 host 30\n${nan_stamp}${inf_stamp}")
run(0 ${OUT}/hostile_records.log --trajectory ${OUT}/hostile_records.tum --no-progress)
expect_in("${OUT_TEXT}" "20 scans read")
expect_in("${OUT_TEXT}" "skipped: 3 corrupt record")
expect_in("${OUT_TEXT}" "hostile_records.log:21: FLASER: no readings")
expect_in("${OUT_TEXT}" "hostile_records.log:22: FLASER: ipc_timestamp 'nan' is not finite")
expect_in("${OUT_TEXT}" "hostile_records.log:23: FLASER: ipc_timestamp '1e999' is not finite")
expect_lines(${OUT}/hostile_records.tum 20)
file(READ ${OUT}/hostile_records.tum tum)
if(tum MATCHES "nan|inf")
  message(FATAL_ERROR "non-finite value in the trajectory:\n${tum}")
endif()
if(NOT ERR_TEXT STREQUAL "")
  message(FATAL_ERROR "stderr not empty:\n${ERR_TEXT}")
endif()
run(4 ${OUT}/hostile_records.log --strict --no-progress)
expect_in("${ERR_TEXT}" "navmap_replay: error: .*hostile_records.log:21: FLASER: no readings")

# 2. A resolution of 1e308 (a hang), a PARAM of 1e300 with readings of 1e7 m (a hang or
#    bad_alloc), a robot pose of 1e300 (thousands of Ceres log lines): all named, none printed.
file(WRITE ${OUT}/hostile_limits.log
     "ROBOTLASER1 0 -1.5708 3.14159 1e308 81.9 0.01 0 3 1.0 1.0 1.0 0 0 0 0 0 0 0 0 0 0 0 0 100.0 h 100.0\n"
     "PARAM robot_front_laser_max 1e300\n")
flaser(far 90 1e7 0.25)
flaser(pose 90 2.5 0.3 "1e300 1e300 0")
file(APPEND ${OUT}/hostile_limits.log "${far}${pose}${good}")
run(0 ${OUT}/hostile_limits.log --no-progress)
expect_in("${OUT_TEXT}" "21 scans read")
expect_in("${OUT_TEXT}" "hostile_limits.log:1: ROBOTLASER1: angular step 1e\\+308 rad is outside")
expect_in("${OUT_TEXT}" "hostile_limits.log:2: PARAM robot_front_laser_max '1e300' is beyond limits::kMaxRangeM")
expect_in("${OUT_TEXT}" "hostile_limits.log:4: FLASER: odom_x '1e300' is beyond limits::kMaxCoordinateM")
if(NOT ERR_TEXT STREQUAL "")
  message(FATAL_ERROR "stderr not empty:\n${ERR_TEXT}")
endif()

# 3. A control byte in line 1 leaves a text log (that line is damaged, the others are kept); an
#    overlong line is skipped and reading goes on.
set(TOOL ${SEGMENT})
string(ASCII 1 soh)
string(REPLACE "host 1.5\n" "host 1.5${soh}\n" ctrl "${good}")
file(WRITE ${OUT}/hostile_ctrl.log "${ctrl}")
run(0 ${OUT}/hostile_ctrl.log)
expect_in("${OUT_TEXT}" "hostile_ctrl.log: 20 records, 19 scans")
expect_in("${OUT_TEXT}" "hostile_ctrl.log:1: FLASER: control byte 0x01 at column [0-9]+: a damaged line")
string(REPEAT "1 " 600000 long)
file(WRITE ${OUT}/hostile_long.log "${good}FLASER 3 ${long}\n${good}")
run(0 ${OUT}/hostile_long.log)
expect_in("${OUT_TEXT}" "hostile_long.log: 41 records, 40 scans")
expect_in("${OUT_TEXT}" "hostile_long.log:21: line of 1200009 bytes, longer than limits::kMaxLineBytes")
run(4 ${OUT}/hostile_long.log --strict)
expect_in("${ERR_TEXT}" "hostile_long.log:21: line of 1200009 bytes")

# 4. navmap_eval: quaternions of 1e200 are valid once normalised; a zero one is a bad line,
#    skipped and listed (with --strict, the end of the run); a file with no good line is bad input.
set(TOOL ${EVAL})
file(WRITE ${OUT}/hostile_quat.tum "1.0 0 0 0 0 0 1e200 1e200\n2.0 1 0 0 0 0 1e200 1e200\n")
# Both poses face +y (yaw 90 deg), so a step of 1 m along x is 1 m to the right (-y).
file(WRITE ${OUT}/hostile.relations "1.0 2.0 0 -1 0 0 0 0\n")
run(0 ${OUT}/hostile_quat.tum ${OUT}/hostile.relations)
expect_in("${OUT_TEXT}" "translational error: 0.000 \\+- 0.000 m")
file(WRITE ${OUT}/hostile_zero.tum "1.0 0 0 0 0 0 0 1\n2.0 1 0 0 0 0 0 0\n")
run(5 ${OUT}/hostile_zero.tum ${OUT}/hostile.relations)
expect_in("${OUT_TEXT}" "skipped 1 bad line\\(s\\) of [^\n]*hostile_zero.tum\n")
expect_in("${OUT_TEXT}" "hostile_zero.tum:2: quaternion \\(qx qy qz qw\\): zero norm")
run(3 ${OUT}/hostile_zero.tum ${OUT}/hostile.relations --strict)
expect_in("${ERR_TEXT}" "hostile_zero.tum:2: quaternion \\(qx qy qz qw\\): zero norm")
file(WRITE ${OUT}/hostile_mixed.relations "1.0 2.0 0 -1 0 0 0 0\n1.0 2.0 0 nan 0 0 0 0\n1 2\n")
run(0 ${OUT}/hostile_quat.tum ${OUT}/hostile_mixed.relations --json ${OUT}/hostile_mixed.json)
expect_in("${OUT_TEXT}" "relations: 1 used, 0 skipped")
expect_in("${OUT_TEXT}" "skipped 2 bad line\\(s\\) of [^\n]*hostile_mixed.relations\n")
expect_in("${OUT_TEXT}" "hostile_mixed.relations:2: field 'y': not finite: 'nan'")
expect_in("${OUT_TEXT}" "hostile_mixed.relations:3: expected 8 fields")
file(READ ${OUT}/hostile_mixed.json mixed_json)
expect_in("${mixed_json}" "\"bad_lines\": {\"trajectory\": 0, \"relations\": 2}")
file(WRITE ${OUT}/hostile_far.relations "1.0 2.0 1e300 0 0 0 0 0\n")
run(3 ${OUT}/hostile_quat.tum ${OUT}/hostile_far.relations)
expect_in("${ERR_TEXT}" "hostile_far.relations:1: field 'x': 1e\\+300 beyond limits::kMaxCoordinateM")
