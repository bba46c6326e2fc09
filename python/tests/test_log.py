"""open_log: formats, options, diagnostics, sensor report."""

import math

import pytest

import navmap
from conftest import SENA_SCANS, ticks_while


def test_reads_the_shipped_rawlog(sena_log):
    with navmap.open_log(sena_log) as reader:
        assert reader.format == "mrpt-rawlog" and reader.path == sena_log
        scans = list(reader)
        d = reader.diagnostics
        report = reader.sensor_report
    assert reader.closed
    assert len(scans) == SENA_SCANS == d.scans and d.corrupt == 0 and not d.truncated
    assert d.odometry > 0 and d.records >= d.scans
    assert all(len(s) == 361 for s in scans)
    assert scans[0].odometry is not None and scans[0].source
    assert scans[1].stamp_s > scans[0].stamp_s
    assert report.max_range_m > 0 and report.max_range_source in ("default", "log", "inferred", "flag")
    assert report.range_noise_m > 0 and report.timestamps == "increasing"
    assert report.fov_rad == pytest.approx(math.pi, abs=0.02)
    with pytest.raises(ValueError, match="closed"):
        reader.read()


def test_read_and_progress(sena_log):
    reader = navmap.open_log(sena_log)
    first = reader.read()
    assert isinstance(first, navmap.Scan)
    count = 1
    while reader.read() is not None:
        count += 1
    assert count == SENA_SCANS and reader.read() is None
    reader.close()


def test_options(sena_log):
    reader = navmap.open_log(sena_log, sensor={"max_range_m": 5.0, "range_noise_m": 0.02},
                             infer_scans=10, bag={"scan_topic": "/scan"})
    scan = next(reader)
    assert scan.sensor.max_range_m == 5.0 and scan.sensor.range_noise_m == 0.02
    report = reader.sensor_report
    assert report.max_range_source == "flag" and report.range_noise_source == "flag"
    # With the noise given, its growth with range is still measured from the scans.
    reader = navmap.open_log(sena_log, sensor={"range_noise_m": 0.02}, infer_scans=10)
    scan = next(reader)
    report = reader.sensor_report
    assert report.range_noise_per_m_source == "inferred" and report.range_noise_per_m > 0.0
    assert scan.sensor.range_noise_per_m == report.range_noise_per_m
    grown = next(navmap.open_log(sena_log, sensor={"range_noise_per_m": 0.0}))
    assert grown.sensor.range_noise_per_m == 0.0
    options = navmap.ReaderOptions(strict=True, sensor=navmap.SensorOverrides(max_range_m=5.0))
    options.bag.odom_topic = "/odom"
    assert options.bag.odom_topic == "/odom"
    assert next(navmap.open_log(sena_log, options)).sensor.max_range_m == 5.0
    mounted = navmap.SensorOverrides(T_robot_sensor=(0.5, 0.0, 0.0))
    assert next(navmap.open_log(sena_log, sensor=mounted)).sensor_pose == navmap.Pose2(0.5, 0, 0)
    with pytest.raises(TypeError, match="unknown option 'stric'"):
        navmap.open_log(sena_log, stric=True)


def test_carmen_log(tmp_path):
    path = tmp_path / "tiny.log"
    beams = " ".join(["2.0"] * 181)
    lines = [f"FLASER 181 {beams} {0.1 * k} 0 0 {0.1 * k} 0 0 {k}.0 host {k}.0" for k in range(5)]
    path.write_text("\n".join(lines) + "\n")
    reader = navmap.open_log(str(path))
    assert navmap.detect_format(str(path)) == "carmen" and reader.format == "carmen"
    scans = list(reader)
    assert len(scans) == 5 and len(scans[0]) == 181
    assert scans[3].odometry.x == pytest.approx(0.3)


def test_reading_releases_the_gil(sena_log):
    scans = []
    ticks = ticks_while(lambda: scans.extend(navmap.open_log(sena_log)))
    assert len(scans) == SENA_SCANS
    assert ticks >= SENA_SCANS // 2  # about one a scan: the reader ran without the GIL
