# Runs navmap_segment as a user would and checks exit codes, outputs and messages.

include(${CMAKE_CURRENT_LIST_DIR}/cli_helpers.cmake)

# 1. A full run on the embedded log writes every output.
file(REMOVE ${OUT}/seg.jsonl ${OUT}/summary.json ${OUT}/seg.svg)
run(0 ${LOG} --algorithm iepf --output ${OUT}/seg.jsonl --summary-json ${OUT}/summary.json
    --svg ${OUT}/seg.svg --no-progress)
expect_in("${OUT_TEXT}" "iepf +0\\.030")
expect_in("${OUT_TEXT}" "225 scans")
expect_lines(${OUT}/seg.jsonl 225)
file(STRINGS ${OUT}/seg.jsonl lines)
list(GET lines 0 first)
expect_in("${first}" "^\\{\"index\": 0, \"stamp\": [0-9.]+, \"segments\": \\[\\{\"start\": \\[")
file(READ ${OUT}/summary.json summary)
foreach(key algorithm threshold_m scans t_pre_ms t_seg_ms t_post_ms t_total_ms s_min s_mean s_max
            d_mean_cm d_max_cm)
  expect_in("${summary}" "\"${key}\": ")
endforeach()
expect_in("${summary}" "\"scans\": 225")
file(READ ${OUT}/seg.svg svg)
expect_in("${svg}" "^<svg ")
expect_in("${svg}" "<line ")

# A --summary-json path that cannot be written fails at once, before the log is segmented.
run(1 ${LOG} --summary-json ${OUT}/no_such_dir/summary.json --no-progress)
expect_in("${ERR_TEXT}" "navmap_segment: error: cannot write ${OUT}/no_such_dir/summary.json")
if(OUT_TEXT MATCHES "iepf")
  message(FATAL_ERROR "segmented the log before failing on the summary path:\n${OUT_TEXT}")
endif()

# 2. Each algorithm runs; --sweep reports stability.
foreach(alg sef lt)
  run(0 ${LOG} --algorithm ${alg} --threshold-m 0.08 --no-progress)
  expect_in("${OUT_TEXT}" "${alg} +0\\.080")
endforeach()
run(0 ${LOG} --sweep --no-progress)
expect_in("${OUT_TEXT}" "stability: s_mean varies by")

# 3. Usage errors: exit 2 with a message naming the problem.
run(2 ${LOG} --algorithm hough)
expect_in("${ERR_TEXT}" "navmap_segment: error: --algorithm: unknown algorithm 'hough'")
run(2 ${LOG} --threshold-m abc)
expect_in("${ERR_TEXT}" "--threshold-m: not a number: 'abc'")
run(2 ${LOG} --threshold-m 0)
expect_in("${ERR_TEXT}" "IepfParams.distance.base_m = 0: must be > 0")
run(2 ${LOG} --frobnicate)
expect_in("${ERR_TEXT}" "unknown option --frobnicate")
run(2)
expect_in("${ERR_TEXT}" "no LOG given")
run(0 --print-config --algorithm lt)
expect_in("${OUT_TEXT}" "\nsegmenter.lt.seed_points = 4\n")
expect_in("${OUT_TEXT}" "\nsegmenter.algorithm = lt\n")
# The printed configuration is valid --config input and reads back to the same print.
run(0 --print-config --algorithm sef --threshold-m 0.07 --fov-deg 270)
set(printed "${OUT_TEXT}")
expect_in("${printed}" "\nsegmenter.sef.jump.base_m = 0.07\n")
expect_in("${printed}" "\nsensor.fov_deg = 270\n")
file(WRITE ${OUT}/segment_printed.cfg "${printed}")
run(0 --print-config --config ${OUT}/segment_printed.cfg)
if(NOT OUT_TEXT STREQUAL printed)
  message(FATAL_ERROR "--print-config of the printed config differs:\n${OUT_TEXT}\nvs\n${printed}")
endif()
# Its keys are the segmenter's and the sensor's: a mapper key is unknown; violations name the line.
file(WRITE ${OUT}/segment_bad.cfg "correlator.rounds = 3\n")
run(2 ${LOG} --config ${OUT}/segment_bad.cfg)
expect_in("${ERR_TEXT}" "segment_bad.cfg:1: unknown key 'correlator.rounds'")
file(WRITE ${OUT}/segment_bad.cfg "segmenter.iepf.post.min_points = 99999999999\n")
run(2 ${LOG} --config ${OUT}/segment_bad.cfg)
expect_in("${ERR_TEXT}" "segment_bad.cfg:1: segmenter.iepf.post.min_points: bad value '99999999999'")
file(WRITE ${OUT}/segment_bad.cfg "\nsegmenter.iepf.post.min_points = 1\n")
run(2 ${LOG} --config ${OUT}/segment_bad.cfg)
expect_in("${ERR_TEXT}" "segment_bad.cfg:2: segmenter.iepf.post.min_points: IepfParams.post.min_points = 1: must be >= 2")

# 4. A missing file: exit 3 naming it.
run(3 ${OUT}/does-not-exist.log)
expect_in("${ERR_TEXT}" "does-not-exist.log")

# 5. A CARMEN log with a corrupt line: counted and skipped, the rest plays; --strict stops.
set(beams "")
foreach(i RANGE 1 181)
  string(APPEND beams " 2.0")
endforeach()
set(good "FLASER 181${beams} 0 0 0 0 0 0")
file(WRITE ${OUT}/corrupt.log "${good} 1.0 host 1.0\nFLASER 181 1.0 oops\n${good} 2.0 host 2.0\n${good} 3.0 host 3.0\n")
run(0 ${OUT}/corrupt.log --no-progress)
expect_in("${OUT_TEXT}" "3 scans")
expect_in("${OUT_TEXT}" "skipped: 1 corrupt record")
expect_in("${OUT_TEXT}" "corrupt.log:2: ")
run(4 ${OUT}/corrupt.log --strict --no-progress)
expect_in("${ERR_TEXT}" "navmap_segment: error: .*corrupt.log:2: ")

# 6. mit-csail, when ../shared is present.
if(EXISTS ${SHARED}/mit-csail/mit-csail.clf)
  run(0 ${SHARED}/mit-csail/mit-csail.clf --algorithm lt --no-progress)
  expect_in("${OUT_TEXT}" "1988 scans")
endif()

# --infer-scans: a whole number of scans in [1, 10000], else a usage error naming it.
foreach(bad 0 2.5 10001 abc)
  run(2 ${LOG} --infer-scans ${bad} --no-progress)
  expect_in("${ERR_TEXT}" "navmap_segment: error: --infer-scans: ")
endforeach()
run(0 ${LOG} --infer-scans 1 --no-progress)
