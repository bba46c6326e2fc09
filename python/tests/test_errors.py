"""Bad input raises, with the C++ message."""

import os

import pytest

import navmap


def test_bad_parameters_raise_value_error_naming_the_field():
    with pytest.raises(ValueError) as e:
        navmap.IepfSegmenter(distance={"base_m": -1.0})
    assert str(e.value) == "invalid parameters:\n  IepfParams.distance.base_m = -1: must be > 0"
    assert isinstance(e.value, navmap.InvalidArgument) and isinstance(e.value, navmap.Error)
    assert e.value.violations == [("IepfParams.distance.base_m", "-1", "must be > 0")]


def test_every_violation_is_listed():
    with pytest.raises(ValueError) as e:
        navmap.IncrementalMapper(correlator={"rounds": 0, "final_gate_m": 2.0}, retry_below_fraction=2.0)
    message = str(e.value)
    assert message.startswith("invalid parameters:\n")
    assert "CorrelatorParams.rounds = 0: must be >= 1" in message
    assert "CorrelatorParams.final_gate_m = 2: must be in (0, initial_gate_m]" in message
    assert "MapperParams.retry_below_fraction = 2: must be in [0, 1]" in message
    assert len(e.value.violations) == 3


@pytest.mark.parametrize("make, field", [
    (lambda: navmap.SefSegmenter(post={"min_points": 1}), "SefParams.post.min_points = 1"),
    (lambda: navmap.LtSegmenter(seed_points=1), "LtParams.seed_points = 1"),
    (lambda: navmap.Segmenter(algorithm="lt", lt={"distance": {"per_range": -1.0}}),
     "LtParams.distance.per_range = -1"),
    (lambda: navmap.NavMap(merge_angle_rad=2.0), "MapParams.merge_angle_rad = 2"),
    (lambda: navmap.IepfSegmenter(noise_alpha=float("nan")), "IepfParams.noise_alpha = nan"),
    (lambda: navmap.evaluate_relations([], [], max_dt_s=0.0), "RelationsParams.max_dt_s = 0"),
])
def test_component_constructors_validate(make, field):
    with pytest.raises(ValueError, match="invalid parameters:") as e:
        make()
    assert field in str(e.value)


def test_params_validate_lists_the_rules():
    p = navmap.CorrelatorParams(rounds=0)
    assert p.validate() == [("CorrelatorParams.rounds", "0", "must be >= 1")]


def test_unknown_fields_and_bad_types():
    with pytest.raises(TypeError, match="IepfParams has no field 'merg'"):
        navmap.IepfParams(merg=True)
    with pytest.raises(TypeError, match="MapperParams has no field 'foo'"):
        navmap.IncrementalMapper(foo=1)
    with pytest.raises(TypeError):
        navmap.CorrelatorParams(rounds=2.5)  # an int field
    with pytest.raises(ValueError, match="SegmenterParams.algorithm = split: expected sef, lt or iepf"):
        navmap.Segmenter(algorithm="split")
    with pytest.raises(ValueError, match="CorrelatorParams.matcher = icp: expected"):
        navmap.IncrementalMapper(correlator={"matcher": "icp"})


def test_missing_log_names_the_file(tmp_path):
    path = str(tmp_path / "missing.rawlog")
    with pytest.raises(ValueError) as e:
        navmap.open_log(path)
    assert isinstance(e.value, navmap.ParseError)
    assert str(e.value).startswith(path + ": ")
    assert e.value.file == path and e.value.line == 0


def test_corrupt_rawlog_names_the_file(tmp_path):
    path = tmp_path / "corrupt.rawlog"
    path.write_bytes(bytes(range(256)) * 64 + os.urandom(4096))
    with pytest.raises(navmap.ParseError) as e:
        list(navmap.open_log(str(path), strict=True))
    assert str(path) in str(e.value) and e.value.file == str(path)


def test_corrupt_carmen_record(tmp_path):
    path = tmp_path / "bad.log"
    good = "FLASER 3 1.0 1.0 1.0 0 0 0 0 0 0 {t}.0 host {t}.0\n"
    path.write_text(good.format(t=1) + "FLASER 3 1.0 oops 1.0 0 0 0 0 0 0 2.0 host 2.0\n" +
                    good.format(t=3))
    reader = navmap.open_log(str(path))
    assert len(list(reader)) == 2
    d = reader.diagnostics
    assert d.corrupt == 1 and d.messages[0].startswith(f"{path}:2: ")
    with pytest.raises(navmap.ParseError) as e:
        list(navmap.open_log(str(path), strict=True))
    assert e.value.line == 2 and str(e.value).startswith(f"{path}:2: ")


def test_bad_reader_options(sena_log):
    with pytest.raises(ValueError, match="infer_scans"):
        navmap.open_log(sena_log, infer_scans=0)
    with pytest.raises(ValueError, match="SensorOverrides.max_range_m = -1"):
        navmap.open_log(sena_log, sensor={"max_range_m": -1.0})


def test_corrupt_map_names_file_and_line(tmp_path):
    path = tmp_path / "map.json"
    path.write_text('{"format": "navmap-map",\n "version": 2}\n')
    with pytest.raises(navmap.ParseError) as e:
        navmap.NavMap.load(str(path))
    assert str(e.value).startswith(f"{path}:")
    assert "version" in str(e.value) and e.value.line >= 1
    with pytest.raises(ValueError, match="cannot open"):
        navmap.load_map(str(tmp_path / "none.json"))


def test_bad_trajectory_file(tmp_path):
    path = tmp_path / "t.tum"
    path.write_text("1 0 0 0 0 0 0 1\n2 0 x 0 0 0 0 1\n")
    with pytest.raises(navmap.ParseError) as e:
        navmap.read_tum(str(path))
    assert e.value.line == 2 and "y" in str(e.value)
    trajectory, skipped, messages = navmap.read_tum(str(path), lenient=True)
    assert trajectory.shape == (1, 4) and skipped == 1 and messages[0].startswith(f"{path}:2: ")


def test_unwritable_files_raise_navmap_error(tmp_path):
    with pytest.raises(navmap.Error, match="cannot"):
        navmap.NavMap().save(str(tmp_path / "no" / "such" / "dir.json"))
    with pytest.raises(navmap.Error):
        navmap.write_tum(str(tmp_path / "no" / "t.tum"), [])


def test_bad_sensor_data_is_counted_not_raised():
    # NaN, negative and far readings are classified; beams beyond the limits are set aside
    ranges = [1.0, float("nan"), -1.0, 5000.0] + [2.0] * 50
    angles = [0.01 * k for k in range(len(ranges))]
    angles[5] = 1e6  # no scanner has such a beam
    scan = navmap.Scan(ranges, angles, sensor=navmap.SensorModel(max_range_m=30.0))
    assert not scan.consistent()
    mapper = navmap.IncrementalMapper()
    step = mapper.process(scan)
    assert step.sanitized == 1 and step.prediction == "first-scan"
    result = navmap.segment(scan)  # the segmenter sets the beam at 1e6 rad aside too
    assert result.diagnostics.invalid_beams.not_finite == 2
    assert result.diagnostics.invalid_beams.non_positive == 1
    assert result.diagnostics.invalid_beams.max_range == 1
    empty = navmap.Scan([], [])
    assert len(navmap.segment(empty)) == 0 and mapper.process(empty).segments == 0
