#!/usr/bin/env python3
"""The Python bindings' cost, side by side with the C++ in one run.

1. Segmenting one 361-beam scan of the shipped SICK log (cycling through its 225 scans, as
   bench/segment_bench does): navmap.Segmenter.run from Python, with and without turning the
   result into its (N, 4) endpoint array, against segment_bench's BM_Sena361 (the C++
   Segmenter::Run reusing its result). Target: Python <= 2 x C++ + 5 us.
2. Mapping the shipped log: open_log + IncrementalMapper.process from Python against
   navmap_replay's own wall time (the time it prints: reading, mapping, no process start).
   Target: Python <= 1.1 x navmap_replay.

    PYTHONPATH=build/release/python build/venv/bin/python bench/python_bench.py [--build-dir DIR]

The release build with NAVMAP_BUILD_BENCH (the release preset has it). Each figure is the
median of --repetitions runs; the runs of both sides alternate, so load on the machine hits
both alike.
"""

import argparse
import itertools
import json
import os
import pathlib
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
LOG = ROOT / "data" / "sena_telecom_one_loop.rawlog"


def cpp_segment_us(build, algorithm, min_time_s):
    """Real time per Segmenter::Run call [us] of segment_bench's BM_Sena361/<algorithm>."""
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "bench.json"
        subprocess.run([str(build / "bench" / "segment_bench"),
                        f"--benchmark_filter=^BM_Sena361/{algorithm}$",
                        f"--benchmark_min_time={min_time_s}",
                        f"--benchmark_out={out}", "--benchmark_out_format=json"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        runs = json.loads(out.read_text())["benchmarks"]
    (run,) = [r for r in runs if r["name"] == f"BM_Sena361/{algorithm}"]
    scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3}[run["time_unit"]]
    return run["real_time"] * scale


def python_segment_us(navmap, scans, algorithm, min_time_s, to_array):
    """Time per call [us] of Segmenter.run (and .endpoints) from Python, cycling the scans."""
    segmenter = navmap.Segmenter(algorithm=algorithm)
    run = segmenter.run
    calls = 0
    cycle = itertools.cycle(scans)
    start = time.perf_counter()
    deadline = start + min_time_s
    while True:
        if to_array:
            for scan in itertools.islice(cycle, 1000):
                run(scan).endpoints
        else:
            for scan in itertools.islice(cycle, 1000):
                run(scan)
        calls += 1000
        now = time.perf_counter()
        if now >= deadline:
            return (now - start) / calls * 1e6


def replay_times(build):
    """navmap_replay's own wall time [s] (the time it prints, 10 ms resolution), its median
    time per scan [ms], and the wall time of its process as timed from here [s]."""
    start = time.perf_counter()
    done = subprocess.run([str(build / "apps" / "navmap_replay"), str(LOG), "--no-progress"],
                          check=True, capture_output=True, text=True)
    process_s = time.perf_counter() - start
    wall = re.search(r"wall time ([0-9.]+) s", done.stdout)
    median = re.search(r"time per scan [^:]*: median ([0-9.]+) ms", done.stdout)
    if not wall or not median:
        sys.exit("navmap_replay printed no wall time:\n" + done.stdout)
    return float(wall.group(1)), float(median.group(1)), process_s


def python_map_times(navmap):
    """Wall time [s] of reading and mapping the shipped log from Python, and the median time
    of one process() call as timed from Python [ms]."""
    start = time.perf_counter()
    mapper = navmap.IncrementalMapper()
    per_scan = []
    for scan in navmap.open_log(str(LOG)):
        t0 = time.perf_counter()
        mapper.process(scan)
        per_scan.append(time.perf_counter() - t0)
    elapsed = time.perf_counter() - start
    assert mapper.scans == 225
    return elapsed, statistics.median(per_scan) * 1e3


def machine():
    model = ""
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model or platform.processor()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--build-dir", default=str(ROOT / "build" / "release"))
    parser.add_argument("--repetitions", type=int, default=5)
    parser.add_argument("--min-time", type=float, default=0.5,
                        help="seconds each segmentation measurement runs")
    args = parser.parse_args()
    build = pathlib.Path(args.build_dir)
    sys.path.insert(0, str(build / "python"))
    import navmap

    print(f"machine: {machine()}; python {platform.python_version()}")
    scans = list(navmap.open_log(str(LOG)))
    print("\nsegmenting one 361-beam scan of the shipped log, median of "
          f"{args.repetitions} runs [us per scan]")
    print(f"{'':6} {'C++':>8} {'Python':>8} {'+array':>8} {'target':>8}  ratio (+array)")
    for algorithm in ("sef", "lt", "iepf"):
        cpp, py, py_array = [], [], []
        for _ in range(args.repetitions):
            cpp.append(cpp_segment_us(build, algorithm, args.min_time))
            py.append(python_segment_us(navmap, scans, algorithm, args.min_time, False))
            py_array.append(python_segment_us(navmap, scans, algorithm, args.min_time, True))
        c, p, a = (statistics.median(v) for v in (cpp, py, py_array))
        target = 2.0 * c + 5.0
        verdict = "met" if a <= target else "MISSED"
        print(f"{algorithm:6} {c:8.2f} {p:8.2f} {a:8.2f} {target:8.2f}  "
              f"{p / c:.2f}x ({a / c:.2f}x) {verdict}")

    print(f"\nmapping the shipped log (225 scans), median of {args.repetitions} runs [s]")
    replay, replay_median, replay_process, python, python_median = [], [], [], [], []
    for _ in range(args.repetitions):
        wall, median, process = replay_times(build)
        replay.append(wall)
        replay_median.append(median)
        replay_process.append(process)
        wall, median = python_map_times(navmap)
        python.append(wall)
        python_median.append(median)
    r, p = statistics.median(replay), statistics.median(python)
    print(f"navmap_replay {r:.3f} (its own wall time; the process {statistics.median(replay_process):.3f})"
          f"  Python {p:.3f}  ratio {p / r:.3f} (target <= 1.1: "
          f"{'met' if p <= 1.1 * r else 'MISSED'})")
    print(f"  runs: navmap_replay {', '.join(f'{v:.3f}' for v in replay)}; "
          f"Python {', '.join(f'{v:.3f}' for v in python)}")
    print(f"  median per scan [ms]: navmap_replay {statistics.median(replay_median):.3f} "
          f"(segmentation + correlation + map update), Python process() "
          f"{statistics.median(python_median):.3f} (the call, as timed from Python)")

if __name__ == "__main__":
    main()
