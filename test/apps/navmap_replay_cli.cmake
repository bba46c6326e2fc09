# Runs navmap_replay as a user would: outputs, config handling, bad input.

include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)

# 1. The shipped log: every output, one trajectory line per scan.
file(REMOVE ${OUT}/replay.tum ${OUT}/replay.json ${OUT}/replay.svg ${OUT}/replay.csv
     ${OUT}/replay_summary.json)
run(0 ${LOG} --trajectory ${OUT}/replay.tum --map ${OUT}/replay.json --svg ${OUT}/replay.svg
    --report ${OUT}/replay.csv --summary-json ${OUT}/replay_summary.json --no-progress)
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
# The summary as JSON (parsed by CMake's JSON reader): the same facts as the text.
file(READ ${OUT}/replay_summary.json summary)
foreach(check "scans;225" "scans_read;225" "sensor;range_noise_m;source;log" "sensor;timestamps;status;increasing"
        "sensor;no_return_rule;SICK reserved band" "skipped;corrupt;0" "skipped;truncated;OFF")
  list(POP_BACK check expected)
  string(JSON got ERROR_VARIABLE why GET "${summary}" ${check})
  if(NOT why STREQUAL "NOTFOUND" OR NOT got STREQUAL expected)
    message(FATAL_ERROR "summary JSON ${check}: '${got}' (${why}), expected '${expected}'")
  endif()
endforeach()
string(JSON noise GET "${summary}" sensor range_noise_m value)
if(NOT (noise GREATER 0.0099 AND noise LESS 0.0101))
  message(FATAL_ERROR "summary JSON range noise ${noise}, expected the log's 0.01 m")
endif()
string(JSON inserted GET "${summary}" inserted)
string(JSON segments GET "${summary}" map segments)
expect_in("${OUT_TEXT}" "scans: 225 processed, ${inserted} inserted")
expect_in("${OUT_TEXT}" "map: ${segments} segments")
# Loop closure, on by default: the log is one loop, so it finds some, and the JSON says the same.
string(JSON loops GET "${summary}" loops loops)
string(JSON queries GET "${summary}" loops queries)
if(NOT loops GREATER 0)
  message(FATAL_ERROR "summary JSON: ${loops} loops on a log of one loop")
endif()
expect_in("${OUT_TEXT}" "loop closure: ${queries} scans looked for a loop, [0-9]+ had an earlier")
expect_in("${OUT_TEXT}" "near enough, ${loops} loops found; the pose graph solved [0-9]+ times")
expect_in("${OUT_TEXT}" "the trajectory and the map are the corrected ones")
# --no-close-loops, and its config key: the tracked poses, other than the corrected ones.
run(0 ${LOG} --no-close-loops --trajectory ${OUT}/tracked.tum --summary-json ${OUT}/tracked.json
    --no-progress)
expect_in("${OUT_TEXT}" "loop closure: off \\(--no-close-loops\\)")
file(READ ${OUT}/tracked.json tracked)
string(JSON off TYPE "${tracked}" loops)
if(NOT off STREQUAL "NULL")
  message(FATAL_ERROR "summary JSON loops with --no-close-loops: '${off}', expected null")
endif()
file(READ ${OUT}/tracked.tum tracked_tum)
file(READ ${OUT}/replay.tum closed_tum)
if(tracked_tum STREQUAL closed_tum)
  message(FATAL_ERROR "the loops found moved no pose")
endif()
file(WRITE ${OUT}/no_loops.cfg "loops.enabled = false\n")
run(0 ${LOG} --config ${OUT}/no_loops.cfg --trajectory ${OUT}/tracked_cfg.tum --no-progress)
expect_in("${OUT_TEXT}" "loop closure: off")
file(READ ${OUT}/tracked_cfg.tum tracked_cfg_tum)
if(NOT tracked_cfg_tum STREQUAL tracked_tum)
  message(FATAL_ERROR "loops.enabled = false is not --no-close-loops")
endif()
file(WRITE ${OUT}/bad_loops.cfg "loops.min_travel_m = 0\n")
run(2 ${LOG} --config ${OUT}/bad_loops.cfg)
expect_in("${ERR_TEXT}" "min_travel_m")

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
expect_in("${ERR_TEXT}" "bad.cfg:1: correlator.rounds: CorrelatorParams.rounds = 0: must be >= 1")
# The printed configuration is valid --config input and reads back to the same print.
run(0 --print-config --matcher point-point --algorithm sef --no-odometry --max-range-m 30.5
    --sensor-pose 0.1,-0.2,0.3)
set(printed "${OUT_TEXT}")
expect_in("${printed}" "\ncorrelator.matcher = point-point\n")
expect_in("${printed}" "\nsegmenter.algorithm = sef\n")
expect_in("${printed}" "\nuse_odometry = false\n")
expect_in("${printed}" "\nsensor.max_range_m = 30.5\n")
# (the heading as the pose keeps it, wrapped into (-pi, pi]: 0.29999999999999982)
expect_in("${printed}" "\nsensor.pose = 0.1,-0.2,0\\.[0-9]+\n")
expect_in("${printed}" "\nmap.merge_angle_rad = 0.05235987755982989\n")
file(WRITE ${OUT}/printed.cfg "${printed}")
run(0 --print-config --config ${OUT}/printed.cfg)
if(NOT OUT_TEXT STREQUAL printed)
  message(FATAL_ERROR "--print-config of the printed config differs:\n${OUT_TEXT}\nvs\n${printed}")
endif()
# Hostile configs (the classes of ../shared/repro/config_*.cfg): exit 2 naming file:line, key.
file(WRITE ${OUT}/rounds.cfg "correlator.rounds = 4294967297\n")
run(2 ${LOG} --config ${OUT}/rounds.cfg)
expect_in("${ERR_TEXT}" "navmap_replay: error: [^\n]*rounds.cfg:1: correlator.rounds: bad value '4294967297' \\(out of the range of an integer")
file(WRITE ${OUT}/gate.cfg "# inf\ncorrelator.initial_gate_m = inf\n")
run(2 ${LOG} --config ${OUT}/gate.cfg)
expect_in("${ERR_TEXT}" "gate.cfg:2: correlator.initial_gate_m: bad value 'inf' \\(not a finite number\\)")
foreach(cell 1e-4 1e-300)
  file(WRITE ${OUT}/cell.cfg "map.cell_size_m = ${cell}\n")
  run(2 ${LOG} --config ${OUT}/cell.cfg)
  expect_in("${ERR_TEXT}" "cell.cfg:1: map.cell_size_m: MapParams.cell_size_m = [0-9.e+-]+: must be in \\[0.1, 1e6\\)")
endforeach()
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

# --infer-scans: a whole number of scans in [1, 10000], else a usage error naming it.
foreach(bad 0 2.5 10001 abc)
  run(2 ${LOG} --infer-scans ${bad} --no-progress)
  expect_in("${ERR_TEXT}" "navmap_replay: error: --infer-scans: ")
endforeach()
run(0 ${LOG} --infer-scans 1 --no-progress)
