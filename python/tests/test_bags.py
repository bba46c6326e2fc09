"""ROS bags through open_log: the bags of the shipped rawlog, written by rosbags and mcap (the
bag_fixtures test), give its scans; topics are chosen by option, an ambiguous one raises with
the bag's topics listed."""

import numpy as np
import pytest

import navmap
from conftest import BAG_DIR, SENA_SCANS

KINDS = ["ros1.bag", "ros1-bz2.bag", "ros1-lz4.bag", "ros2-sqlite3", "ros2-mcap",
         "ros2-mcap-zstd", "mcap-lz4.mcap"]


def bag(name, kind):
    path = BAG_DIR / f"{name}-{kind}"
    assert path.exists(), f"{path} is missing: the bag_fixtures test writes it"
    return str(path)


@pytest.mark.parametrize("kind", KINDS)
def test_a_bag_gives_the_scans_of_the_rawlog(sena_scans, kind):
    with navmap.open_log(bag("sena", kind), sensor={"range_noise_m": 0.01}) as reader:
        scans = list(reader)
        d = reader.diagnostics
        assert reader.format == ("ros1-bag" if kind.startswith("ros1") else "ros2-bag")
    assert len(scans) == SENA_SCANS == d.scans and d.corrupt == 0
    assert "scans from /scan, odometry from /odom" in d.notes
    for a, b in zip(sena_scans, scans):
        valid = a.valid
        assert np.array_equal(valid, b.valid)
        assert np.array_equal(a.ranges[valid], b.ranges[valid])
        assert np.allclose(a.angles, b.angles, atol=1e-6)
        assert b.odometry is not None
        assert abs(a.odometry.x - b.odometry.x) < 1e-9 and abs(a.odometry.theta - b.odometry.theta) < 1e-9


def test_the_scan_topic_is_chosen_by_option():
    with pytest.raises(navmap.ParseError, match="2 sensor_msgs/LaserScan topics: choose one with --scan-topic"):
        navmap.open_log(bag("hall-tf", "ros2-mcap"))
    scans = list(navmap.open_log(bag("hall-tf", "ros2-mcap"), bag={"scan_topic": "/scan_rear"}))
    assert len(scans) == 150 and all(s.odometry is not None for s in scans)
