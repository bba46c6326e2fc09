"""NavMap: save/load round trips and queries on a small map."""

import math

import numpy as np
import pytest

import navmap
from test_segment import room_scan


@pytest.fixture(scope="module")
def room():
    """The map of one scan of a 4 m x 3 m room, taken at (1, 0) facing +y."""
    scan = room_scan(noise_m=0.003)
    nav = navmap.NavMap()
    segments = navmap.IepfSegmenter().run(scan).segments
    stats = nav.insert(segments, scan, navmap.Pose2(1.0, 0.0, math.pi / 2))
    assert stats.added + stats.merged == len(segments) and stats.visibility_stored
    return nav


def test_queries_on_a_small_map(room):
    # the room's walls in the map frame: x in [-0.5, 2.5], y in [-2, 2]
    assert 4 <= len(room) <= 5
    assert room.classify((1.0, 0.0)) == "free"
    assert room.classify((1.0, 1.98)) == "occupied"
    assert room.classify((10.0, 10.0)) == "unknown"
    hit = room.ray_cast((1.0, 0.0), (1.0, 0.0), 30.0)
    assert hit is not None and hit.range_m == pytest.approx(1.5, abs=0.02)
    assert hit.point[0] == pytest.approx(2.5, abs=0.02) and hit.from_front
    assert room.ray_cast((1.0, 0.0), (1.0, 0.0), 1.0) is None
    near = room.signed_distance((1.0, 1.8), 0.5)
    assert near is not None and near.signed_distance_m == pytest.approx(-0.2, abs=0.02)
    assert room.segments[near.segment_id].segment.length > 2.0
    behind = room.signed_distance((1.0, 2.1), 0.5)
    assert behind.signed_distance_m == pytest.approx(0.1, abs=0.02)
    assert room.signed_distance((1.0, 0.0), 0.5) is None
    assert near.segment_id in room.segments_near((1.0, 1.8), 0.3)
    assert room.segment_array.shape == (len(room), 4)
    assert all(s.id == i for i, s in enumerate(room.segments))
    assert room.num_points > 100 and room.num_visibility_polygons == 1
    polygon = room.visibility_polygons()[0]
    assert polygon.vertices.shape[1] == 2
    assert polygon.T_map_sensor.to_tuple() == pytest.approx((1.0, 0.0, math.pi / 2))  # float
    corners = [s for s in room.segments if s.start_kind == "corner" or s.end_kind == "corner"]
    assert corners and room.polygons()
    assert room.nearest_point((1.0, 1.98), 0.1) is not None
    assert room.points_near((1.0, 1.98), 0.2).shape[1] == 2


def test_save_load_round_trip(room, tmp_path):
    path = tmp_path / "room.json"
    room.save(str(path))
    loaded = navmap.NavMap.load(str(path))
    assert loaded.to_json() == room.to_json()
    loaded.save(str(tmp_path / "again.json"))
    assert (tmp_path / "again.json").read_bytes() == path.read_bytes()
    np.testing.assert_array_equal(loaded.segment_array, room.segment_array)
    assert loaded.classify((1.0, 0.0)) == "free"
    assert navmap.NavMap.from_json(room.to_json()).polygons() == room.polygons()
    assert navmap.load_map(str(path)).to_json() == room.to_json()


def test_mapped_log_round_trip(sena_scans, tmp_path):
    mapper = navmap.IncrementalMapper()
    for scan in sena_scans[:40]:
        mapper.process(scan)
    navmap.save_map(mapper.map, str(tmp_path / "sena.json"))
    loaded = navmap.load_map(str(tmp_path / "sena.json"))
    assert len(loaded) == len(mapper.map) > 10
    assert loaded.to_json() == mapper.map.to_json()
    mapper.map.save_svg(str(tmp_path / "sena.svg"), trajectory=[navmap.Pose2()], caption="test")
    assert (tmp_path / "sena.svg").read_text().startswith("<")


def test_map_parameters():
    nav = navmap.NavMap(merge_gap_m=0.5)
    assert nav.params.merge_gap_m == 0.5 and nav.empty and len(nav) == 0
    assert nav.classify((0.0, 0.0)) == "unknown"
