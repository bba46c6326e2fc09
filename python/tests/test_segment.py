"""Segmentation from Python against the C++ tools, and the segment arrays."""

import json
import math
import subprocess

import numpy as np
import pytest

import navmap
from conftest import SEGMENT_DUMP, SEGMENT_TOOL

ALGORITHMS = ["sef", "lt", "iepf"]


def run(*args):
    done = subprocess.run([str(a) for a in args], capture_output=True, text=True)
    assert done.returncode == 0, f"{args[0]} failed ({done.returncode}):\n{done.stderr}"
    return done.stdout


def python_segments(scans, algorithm):
    segmenter = navmap.Segmenter(algorithm=algorithm)
    return [segmenter.run(scan) for scan in scans]


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_same_segments_as_navmap_segment_output(algorithm, sena_log, sena_scans, tmp_path):
    # navmap_segment --output prints metres with 4 decimals and stamps with 6: the Python
    # values, printed the same way, must read back to the same numbers (to 1e-12).
    out = tmp_path / "segments.jsonl"
    run(SEGMENT_TOOL, sena_log, "--algorithm", algorithm, "--output", out, "--no-progress")
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    results = python_segments(sena_scans, algorithm)
    assert len(lines) == len(results) == len(sena_scans)
    total = 0
    for line, scan, result in zip(lines, sena_scans, results):
        assert line["index"] == lines.index(line)
        assert abs(line["stamp"] - float("%.6f" % scan.stamp_s)) <= 1e-12
        assert len(line["segments"]) == len(result), f"scan {line['index']}"
        for expected, (x0, y0, x1, y1), n in zip(line["segments"], result.endpoints, result.num_points):
            printed = [float("%.4f" % v) for v in (x0, y0, x1, y1)]
            assert np.max(np.abs(np.array(expected["start"] + expected["end"]) - printed)) <= 1e-12
            assert expected["points"] == n
            total += 1
    assert total > 1000


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_same_segments_as_cpp_at_full_precision(algorithm, sena_log, sena_scans):
    lines = [json.loads(line) for line in run(SEGMENT_DUMP, sena_log, algorithm).splitlines()]
    results = python_segments(sena_scans, algorithm)
    assert len(lines) == len(results)
    for line, result in zip(lines, results):
        expected = np.array(line["segments"], dtype=float).reshape(-1, 5)
        assert expected.shape[0] == len(result), f"scan {line['index']}"
        assert np.max(np.abs(expected[:, :4] - result.endpoints), initial=0.0) <= 1e-12
        assert (expected[:, 4] == result.num_points).all()


def test_arrays_and_objects_agree(sena_scans):
    result = navmap.IepfSegmenter().run(sena_scans[10])
    assert len(result) > 3
    assert result.endpoints.shape == (len(result), 4) and result.endpoints.dtype == np.float64
    assert result.num_points.dtype == np.int32 and result.beams.shape == (len(result), 2)
    for row, n, beams, line, segment in zip(result.endpoints, result.num_points, result.beams,
                                             result.lines, result):
        assert tuple(row) == segment.start + segment.end
        assert n == segment.num_points and tuple(beams) == (segment.first_beam, segment.last_beam)
        assert tuple(line) == segment.line
        assert segment.length == pytest.approx(math.dist(segment.start, segment.end))
    assert result[-1].end == result.segments[-1].end
    d = result.diagnostics
    assert d.beams == 361 and d.segments == len(result)
    assert d.points_in_segments == int(result.num_points.sum())


@pytest.mark.parametrize("cls", [navmap.SefSegmenter, navmap.LtSegmenter])
def test_successive_equals_batch(cls, sena_scans):
    segmenter = cls()
    for scan in sena_scans[::20]:
        batch = segmenter.run(scan)
        segmenter.begin(scan.sensor)
        streamed = segmenter.push_beams(scan.ranges[:100], scan.angles[:100])
        for r, a in zip(scan.ranges[100:], scan.angles[100:]):
            segment = segmenter.push(float(r), float(a))
            if segment is not None:
                streamed.append(segment)
        streamed += segmenter.end()
        assert [s.start + s.end for s in streamed] == [s.start + s.end for s in batch]
        assert [s.num_points for s in streamed] == [s.num_points for s in batch]
        assert segmenter.stream_diagnostics.segments == len(batch)


def room_scan(half_x=2.0, half_y=1.5, beams=720, noise_m=0.0, seed=1):
    """A 360-degree scan from the middle of a rectangular room, optionally noisy."""
    angles = np.linspace(-math.pi, math.pi, beams, endpoint=False)
    c, s = np.cos(angles), np.sin(angles)
    with np.errstate(divide="ignore"):
        tx = np.where(np.abs(c) > 1e-12, half_x / np.abs(c), np.inf)
        ty = np.where(np.abs(s) > 1e-12, half_y / np.abs(s), np.inf)
    ranges = np.minimum(tx, ty)
    ranges += np.random.default_rng(seed).normal(0.0, noise_m, beams) if noise_m else 0.0
    sensor = navmap.SensorModel(angular_resolution_rad=2 * math.pi / beams, max_range_m=30.0,
                                range_noise_m=max(noise_m, 0.005))
    return navmap.Scan(ranges, angles, stamp_s=1.0, sensor=sensor)


def test_scan_from_numpy_gives_the_room_walls():
    scan = room_scan()
    assert len(scan) == 720 and scan.valid.all()
    np.testing.assert_array_equal(scan.ranges, scan.ranges.copy())
    result = navmap.segment(scan, algorithm="iepf")
    # four walls; the one behind the sensor is cut where the beams wrap around
    lengths = sorted(s.length for s in result)
    assert 4 <= len(result) <= 5
    assert lengths[-1] == pytest.approx(4.0, abs=0.05)
    for s in result:
        a, b, c = s.line
        assert min(abs(abs(a) - 1), abs(abs(b) - 1)) < 1e-9  # axis-aligned
        assert abs(c) in (pytest.approx(2.0, abs=1e-9), pytest.approx(1.5, abs=1e-9))


def test_scan_inputs():
    ranges = [1.0, 2.0, float("nan"), 0.0, 100.0]
    scan = navmap.Scan.uniform(-0.1, 0.05, ranges, navmap.SensorModel(max_range_m=50.0))
    assert scan.sensor.angular_resolution_rad == pytest.approx(0.05)
    np.testing.assert_allclose(scan.angles, [-0.1, -0.05, 0.0, 0.05, 0.1])
    assert list(scan.status) == [0, 0, 1, 2, 4]
    assert [scan.status_of(i) for i in range(5)] == [
        "valid", "valid", "not_finite", "non_positive", "max_range"]
    assert scan.points().shape == (2, 2)
    scan.odometry = (1.0, 2.0, 0.5)
    assert scan.odometry == navmap.Pose2(1.0, 2.0, 0.5)
    scan.odometry = None
    assert scan.odometry is None
    with pytest.raises(ValueError, match="3 ranges but 2 angles"):
        navmap.Scan([1.0, 2.0, 3.0], [0.0, 0.1])
    with pytest.raises(ValueError, match="1-D"):
        navmap.Scan(np.ones((2, 2)), np.ones((2, 2)))
    # float32 and lists are converted
    a = navmap.Scan(np.ones(3, dtype=np.float32), [0.0, 0.1, 0.2])
    np.testing.assert_array_equal(a.ranges, [1.0, 1.0, 1.0])


def test_parameters_by_object_dict_or_keyword():
    p = navmap.IepfParams(merge=False, distance={"base_m": 0.05})
    assert p.distance.base_m == 0.05 and p.distance.per_range == 0.005 and not p.merge
    p.distance.per_range = 0.01  # nested objects are references
    assert p.to_dict()["distance"] == {"base_m": 0.05, "per_range": 0.01, "noise_sigmas": 3.0}
    assert navmap.IepfSegmenter(p).params == p
    assert navmap.IepfSegmenter(p, noise_alpha=0.0).params.noise_alpha == 0.0
    assert navmap.IepfSegmenter({"merge": False}).params.merge is False
    assert "IepfParams(distance=RangeThreshold(base_m=0.05" in repr(p)
    assert "merge" in navmap.IepfParams.fields
    s = navmap.Segmenter(algorithm="lt", lt={"seed_points": 6})
    assert s.algorithm == "lt"
    sp = navmap.SegmenterParams(algorithm="sef")
    sp.sef.rule = "borges-aldon"
    assert sp.sef.rule == "borges-aldon"
    assert navmap.SefParams().validate() == []
