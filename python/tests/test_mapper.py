"""Mapping from Python against navmap_replay."""

import math
import subprocess

import numpy as np
import pytest

import navmap
from conftest import REPLAY_TOOL, ticks_while


def read_tum_by_hand(path):
    """stamp, x, y, yaw of each line (planar quaternions, as navmap writes them)."""
    rows = []
    for line in open(path):
        if line.strip() and not line.startswith("#"):
            t, x, y, _z, _qx, _qy, qz, qw = map(float, line.split())
            rows.append((t, x, y, 2.0 * math.atan2(qz, qw)))
    return np.array(rows)


@pytest.fixture(scope="module")
def replay(sena_log, tmp_path_factory):
    """replay.*: navmap_replay as it is (loops closed); tracked.*: with --no-close-loops."""
    out = tmp_path_factory.mktemp("replay")
    for name, flags in (("replay", []), ("tracked", ["--no-close-loops"])):
        done = subprocess.run([str(REPLAY_TOOL), sena_log,
                               "--trajectory", str(out / (name + ".tum")),
                               "--map", str(out / (name + ".json")), "--no-progress"] + flags,
                              capture_output=True, text=True)
        assert done.returncode == 0, done.stdout + done.stderr
    return out


@pytest.fixture(scope="module")
def mapped(sena_log):
    mapper = navmap.IncrementalMapper()
    closer = navmap.LoopCloser()
    steps, stamps = [], []
    for scan in navmap.open_log(sena_log):
        steps.append(mapper.process(scan))
        closer.add(scan, steps[-1])
        stamps.append(scan.stamp_s)
    return mapper, steps, stamps, closer


def test_trajectory_equals_navmap_replay(replay, mapped):
    _, steps, stamps, _ = mapped
    expected = read_tum_by_hand(replay / "tracked.tum")
    assert expected.shape == (225, 4) and len(steps) == 225
    got = np.array([(t, s.T_map_robot.x, s.T_map_robot.y, s.T_map_robot.theta)
                    for t, s in zip(stamps, steps)])
    assert np.max(np.abs(got[:, 0] - expected[:, 0])) <= 1e-6  # stamps: 6 decimals
    assert np.max(np.abs(got[:, 1:3] - expected[:, 1:3])) <= 1e-9
    dtheta = np.angle(np.exp(1j * (got[:, 3] - expected[:, 3])))
    assert np.max(np.abs(dtheta)) <= 1e-9
    # and written by the same writer, the files are the same bytes
    np.testing.assert_allclose(navmap.read_tum(str(replay / "tracked.tum")), expected, atol=1e-12)


def test_written_trajectory_and_map_are_navmap_replays(replay, mapped, tmp_path):
    mapper, steps, stamps, _ = mapped
    navmap.write_tum(str(tmp_path / "py.tum"), [(t, s.T_map_robot) for t, s in zip(stamps, steps)])
    assert (tmp_path / "py.tum").read_bytes() == (replay / "tracked.tum").read_bytes()
    mapper.map.save(str(tmp_path / "py.json"))
    assert (tmp_path / "py.json").read_bytes() == (replay / "tracked.json").read_bytes()


def test_loop_closure_is_navmap_replays(replay, mapped, tmp_path):
    _, steps, stamps, closer = mapped
    assert len(closer) == len(steps)
    poses, stats = closer.close()
    assert stats.loops > 0 and stats.candidates >= stats.loops and stats.queries > 0
    assert stats.solves >= 1 and stats.unkept_scans == 0
    navmap.write_tum(str(tmp_path / "closed.tum"), list(zip(stamps, poses)))
    assert (tmp_path / "closed.tum").read_bytes() == (replay / "replay.tum").read_bytes()
    closer.rebuild_map(poses).save(str(tmp_path / "closed.json"))
    assert (tmp_path / "closed.json").read_bytes() == (replay / "replay.json").read_bytes()
    # the loops moved the trajectory
    moved = max(math.hypot(p.x - s.T_map_robot.x, p.y - s.T_map_robot.y)
                for p, s in zip(poses, steps))
    assert moved > 0.01


def test_loop_closure_params():
    assert navmap.LoopClosureParams().min_travel_m == 10.0
    with pytest.raises(ValueError, match="min_travel_m"):
        navmap.LoopCloser(min_travel_m=0.0)
    with pytest.raises(TypeError):
        navmap.LoopCloser(no_such_field=1.0)


def test_step_results(mapped):
    mapper, steps, _, _ = mapped
    assert mapper.scans == 225
    assert steps[0].prediction == "first-scan" and not steps[0].match.usable
    matched = sum(s.match.usable for s in steps)
    assert matched > 200
    step = steps[100]
    assert step.match.covariance.shape == (3, 3)
    assert step.match.inliers <= step.match.scan_points
    assert 0.0 <= step.match.inlier_fraction <= 1.0
    assert step.segments > 0 and step.t_match_ms >= 0.0
    assert 0.0 <= step.t_search_ms <= step.t_match_ms + 1e-9
    assert isinstance(step.searched, bool) and 0.0 <= step.search_score <= 1.0
    assert isinstance(step.search_widened, bool) and isinstance(step.search_widened_kept, bool)
    assert step.search_widened or not step.search_widened_kept
    assert len(mapper.map) > 20


def test_presegmented_scans_give_the_same_steps(sena_scans):
    # Process(scan, segments) with the segments the mapper's own segmenter would give
    a = navmap.IncrementalMapper(segmenter={"algorithm": "lt"})
    b = navmap.IncrementalMapper(segmenter={"algorithm": "lt"})
    lt = navmap.LtSegmenter()
    for scan in sena_scans[:30]:
        sa = a.process(scan)
        sb = b.process(scan, lt.run(scan).segments)
        assert sa.T_map_robot == sb.T_map_robot


def test_process_releases_the_gil(sena_scans):
    mapper = navmap.IncrementalMapper()
    ticks = ticks_while(lambda: [mapper.process(scan) for scan in sena_scans[:60]])
    assert mapper.scans == 60
    assert ticks >= 30  # about one a scan: process() ran without the GIL


def test_mapper_parameters():
    mapper = navmap.IncrementalMapper(correlator={"matcher": "point-point"}, use_odometry=False)
    assert mapper.params.correlator.matcher == "point-point"
    assert mapper.params.use_odometry is False
    p = navmap.MapperParams()
    p.segmenter.algorithm = "sef"
    p.map.merge_gap_m = 0.5
    assert navmap.IncrementalMapper(p).params.map.merge_gap_m == 0.5
    p.search.max_window_rad = 0.5  # every nested table is reachable
    assert navmap.IncrementalMapper(p).params.search.max_window_rad == 0.5
    assert navmap.IncrementalMapper(search={"enabled": False}).params.search.enabled is False


def test_a_scan_of_random_ranges_lies_on_no_surface(sena_scans):
    mapper = navmap.IncrementalMapper()
    for scan in sena_scans[:10]:
        step = mapper.process(scan)
    assert step.surface_fraction > 0.5
    real = sena_scans[10]
    rng = np.random.default_rng(3)
    ranges = rng.uniform(0.5, 20.0, len(real.ranges))
    garbage = navmap.Scan(ranges, real.angles, stamp_s=real.stamp_s, odometry=real.odometry,
                          sensor=real.sensor, sensor_pose=real.sensor_pose)
    segments = len(mapper.map)
    step = mapper.process(garbage)
    assert step.surface_fraction < 0.3
    assert step.match.status == "no-surface" and not step.match.usable and not step.inserted
    assert "no surface" in step.match.message
    assert len(mapper.map) == segments
    assert mapper.process(sena_scans[11]).match.usable
    assert navmap.IncrementalMapper(min_surface_fraction=0.0).params.min_surface_fraction == 0.0
