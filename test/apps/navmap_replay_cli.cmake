# Runs navmap_replay as a user would: outputs, config handling, bad input.

include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)

# 1. The shipped log: every output, one trajectory line per scan.
file(REMOVE ${OUT}/replay.tum ${OUT}/replay.json ${OUT}/replay.svg ${OUT}/replay.csv)
run(0 ${LOG} --trajectory ${OUT}/replay.tum --map ${OUT}/replay.json --svg ${OUT}/replay.svg
    --report ${OUT}/replay.csv --no-progress)
expect_in("${OUT_TEXT}" "scans: 225 processed")
expect_in("${OUT_TEXT}" "time per scan \\(segmentation \\+ correlation \\+ map update\\): median")
expect_in("${OUT_TEXT}" "map: [0-9]+ segments")
expect_lines(${OUT}/replay.tum 225)
file(STRINGS ${OUT}/replay.tum tum)
list(GET tum 0 first)
expect_in("${first}" "^[0-9]+\\.[0-9]+ -?[0-9.]+ -?[0-9.]+ 0 0 0 -?[0-9.]+ -?[0-9.]+$")
expect_lines(${OUT}/replay.csv 226)
file(STRINGS ${OUT}/replay.csv csv)
file(READ ${OUT}/replay.json json)
expect_in("${json}" "\"format\"")
file(READ ${OUT}/replay.svg svg)
expect_in("${svg}" "<line ")

# 2. Every matcher and --no-odometry run.
foreach(m segment-segment point-point)
  run(0 ${LOG} --matcher ${m} --no-progress)
endforeach()
run(0 ${LOG} --no-odometry --no-progress)
expect_in("${OUT_TEXT}" "prediction constant-velocity")

# 3. Configuration: effective values printed; unknown and duplicate keys rejected with the line.
run(0 --print-config)
expect_in("${OUT_TEXT}" "correlator.final_gate_m = 0.15")
file(WRITE ${OUT}/good.cfg "# comment\ncorrelator.rounds = 3\n")
run(0 --print-config --config ${OUT}/good.cfg)
expect_in("${OUT_TEXT}" "correlator.rounds = 3")
file(WRITE ${OUT}/unknown.cfg "correlator.rounds = 3\ncorrelator.roundz = 4\n")
run(2 ${LOG} --config ${OUT}/unknown.cfg)
expect_in("${ERR_TEXT}" "unknown.cfg:2: unknown key 'correlator.roundz'")
file(WRITE ${OUT}/dup.cfg "correlator.rounds = 3\ncorrelator.rounds = 4\n")
run(2 ${LOG} --config ${OUT}/dup.cfg)
expect_in("${ERR_TEXT}" "dup.cfg:2: duplicate key 'correlator.rounds'")
file(WRITE ${OUT}/bad.cfg "correlator.rounds = 0\n")
run(2 ${LOG} --config ${OUT}/bad.cfg)
expect_in("${ERR_TEXT}" "CorrelatorParams.rounds = 0: must be >= 1")
run(2 ${LOG} --matcher icp)
expect_in("${ERR_TEXT}" "unknown matcher 'icp'")

# 4. Bad input in a CARMEN log: a corrupt line, a duplicate and a backward timestamp, a scan
#    with no valid beam, an odometry jump, a last line cut short. Counted and reported; every
#    readable scan is still used.
set(beams "")
foreach(i RANGE 1 181)
  string(APPEND beams " 3.${i}")
endforeach()
set(empty "")
foreach(i RANGE 1 181)
  string(APPEND empty " 81.91")
endforeach()
file(WRITE ${OUT}/bad.log
  "FLASER 181${beams} 0 0 0 0 0 0 1.0 host 1.0\n"
  "FLASER 181${beams} 0 0 0 0.01 0 0 1.1 host 1.1\n"
  "FLASER 181 1.0 oops\n"
  "FLASER 181${beams} 0 0 0 0.02 0 0 1.1 host 1.2\n"
  "FLASER 181${beams} 0 0 0 0.03 0 0 1.05 host 1.3\n"
  "FLASER 181${empty} 0 0 0 0.04 0 0 1.3 host 1.4\n"
  "FLASER 181${beams} 0 0 0 50.0 0 0 1.4 host 1.5\n"
  "FLASER 181${beams} 0 0 0 50.01 0 0 1.5 host 1.6\n"
  "FLASER 181 3.0 3.0")
run(0 ${OUT}/bad.log --no-progress --trajectory ${OUT}/bad.tum)
expect_in("${OUT_TEXT}" "timestamps: going back \\(0 zero, 1 repeated, 1 going back, 0 not finite\\)")
expect_in("${OUT_TEXT}" "trajectory stamps: 2 of 7 scans had a stamp not after the one before")
expect_in("${OUT_TEXT}" "prediction odometry-step: 2")
expect_in("${OUT_TEXT}" "no return: code 81.83 m \\(SICK reserved band\\)")
expect_in("${OUT_TEXT}" "skipped: 2 corrupt record\\(s\\), the log ends inside a record")
expect_in("${OUT_TEXT}" "bad.log:3: ")
expect_in("${OUT_TEXT}" "empty scans \\(no valid beam\\): 1")
expect_in("${OUT_TEXT}" "prediction odometry-jump: 1")
expect_lines(${OUT}/bad.tum 7)
file(STRINGS ${OUT}/bad.tum tum)
# The trajectory's stamps increase strictly: the repeated and the backward one are written 1 us
# after the one before.
list(GET tum 2 third)
list(GET tum 3 fourth)
expect_in("${third}" "^1.100001 ")
expect_in("${fourth}" "^1.100002 ")
list(GET tum 4 fifth)
expect_in("${fifth}" "^1.300000 ")
run(4 ${OUT}/bad.log --strict --no-progress)
expect_in("${ERR_TEXT}" "bad.log:3: ")
