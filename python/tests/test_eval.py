"""The relations metric and TUM files."""

import math

import numpy as np
import pytest

import navmap


def trajectory(n=20):
    t = np.arange(n, dtype=float)
    return np.column_stack([t, np.cos(0.1 * t), np.sin(0.1 * t), 0.1 * t + math.pi / 2])


def relations_of(traj):
    out = []
    for a, b in zip(traj[:-1], traj[1:]):
        T1, T2 = navmap.Pose2(*a[1:]), navmap.Pose2(*b[1:])
        out.append(navmap.Relation(a[0], b[0], T1.between(T2)))
    return out


def test_exact_trajectory_has_no_error():
    traj = trajectory()
    result = navmap.evaluate_relations(traj, relations_of(traj))
    assert result.ok and result.used == 19 and result.skipped == 0
    assert result.translational_m.max < 1e-12 and result.rotational_deg.max < 1e-9
    assert len(result.errors) == 19 and result.errors[3].relation == 3


def test_known_error_and_skipped_relations():
    traj = trajectory()
    relations = relations_of(traj)
    relations[5].T_1_2 = relations[5].T_1_2 * navmap.Pose2(0.1, 0.0, 0.0)
    relations.append(navmap.Relation(100.0, 101.0, navmap.Pose2()))
    result = navmap.evaluate_relations([(t, navmap.Pose2(x, y, th)) for t, x, y, th in traj],
                                       relations, max_dt_s=0.01)
    assert result.used == 19 and result.skipped == 1
    assert result.skipped_relations[0].relation == 19
    assert result.translational_m.max == pytest.approx(0.1, abs=1e-12)
    assert result.translational_m.mean == pytest.approx(0.1 / 19, abs=1e-12)
    assert '"used": 19' in result.to_json()


def test_relations_and_tum_files(tmp_path):
    traj = trajectory()
    navmap.write_tum(str(tmp_path / "t.tum"), traj)
    read = navmap.read_tum(str(tmp_path / "t.tum"))
    assert read.shape == (20, 4)
    np.testing.assert_allclose(read[:, :3], traj[:, :3], atol=1e-9)
    dtheta = np.angle(np.exp(1j * (read[:, 3] - traj[:, 3])))
    assert np.max(np.abs(dtheta)) < 1e-9
    (tmp_path / "r.txt").write_text("# t1 t2 x y z roll pitch yaw\n0 1 0.1 0 0 0 0 0\n")
    relations = navmap.read_relations(str(tmp_path / "r.txt"))
    assert len(relations) == 1 and relations[0].line == 2 and relations[0].T_1_2.x == 0.1
    (tmp_path / "bad.txt").write_text("0 1 0.1 0 0 0 0\n")
    with pytest.raises(navmap.ParseError) as e:
        navmap.read_relations(str(tmp_path / "bad.txt"))
    assert e.value.line == 1
