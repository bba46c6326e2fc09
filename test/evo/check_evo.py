#!/usr/bin/env python3
"""evo reads navmap's trajectories: navmap_replay's TUM output of the simulated hall against
its true poses, scored by `evo_rpe tum` (consecutive pairs, translation) and `evo_ape tum`, and
by navmap_eval's relations metric on the same pairs. Both must give the same mean error.

    check_evo.py NAVMAP_REPLAY NAVMAP_EVAL LOG TRUTH.tum WORKDIR
"""

import json
import math
import subprocess
import sys
import zipfile
from pathlib import Path


def run(cmd):
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f'failed ({out.returncode}): {" ".join(map(str, cmd))}\n{out.stdout}\n{out.stderr}')
    return out.stdout


def stats(zip_path):
    """The statistics evo saved with --save_results, at full precision."""
    with zipfile.ZipFile(zip_path) as z:
        return json.loads(z.read('stats.json'))


def read_tum(path):
    rows = []
    for line in Path(path).read_text().splitlines():
        if line.strip() and not line.startswith('#'):
            v = [float(x) for x in line.split()]
            rows.append((v[0], v[1], v[2], 2 * math.atan2(v[6], v[7])))
    return rows


def main():
    replay, navmap_eval, log, truth, work = sys.argv[1:6]
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    est = work / 'hall.navmap.tum'
    run([replay, log, '--trajectory', est, '--no-progress'])
    evo_bin = Path(sys.executable).parent

    # The relations of the truth's consecutive poses, for navmap_eval.
    poses = read_tum(truth)
    relations = work / 'hall.relations'
    with open(relations, 'w') as f:
        for (t1, x1, y1, a1), (t2, x2, y2, a2) in zip(poses, poses[1:]):
            c, s = math.cos(a1), math.sin(a1)
            dx, dy = x2 - x1, y2 - y1
            yaw = math.atan2(math.sin(a2 - a1), math.cos(a2 - a1))
            f.write(f'{t1:.6f} {t2:.6f} {c * dx + s * dy:.12f} {-s * dx + c * dy:.12f} 0 0 0 {yaw:.12f}\n')
    run([navmap_eval, est, relations, '--json', work / 'eval.json'])
    ours = json.loads((work / 'eval.json').read_text())

    rpe_zip, ape_zip = work / 'rpe.zip', work / 'ape.zip'
    for z in (rpe_zip, ape_zip):
        z.unlink(missing_ok=True)
    run([evo_bin / 'evo_rpe', 'tum', truth, est, '--delta', '1', '--delta_unit', 'f',
         '--pose_relation', 'trans_part', '--no_warnings', '--save_results', rpe_zip])
    run([evo_bin / 'evo_ape', 'tum', truth, est, '--no_warnings', '--save_results', ape_zip])
    rpe_mean, ape_rmse = stats(rpe_zip)['mean'], stats(ape_zip)['rmse']
    nav_mean = ours['translational_m']['mean']
    print(f'evo_rpe mean {rpe_mean:.9f} m, navmap_eval mean {nav_mean:.9f} m over '
          f'{ours["used"]} relations; evo_ape rmse {ape_rmse:.6f} m')
    if not math.isclose(rpe_mean, nav_mean, rel_tol=1e-6, abs_tol=1e-9):
        sys.exit(f'evo_rpe and navmap_eval disagree: {rpe_mean} against {nav_mean}')
    # evo_ape, unaligned: the RMS of the position gaps at matched stamps, computed here too.
    est_poses = {round(t, 6): (x, y) for t, x, y, _ in read_tum(est)}
    gaps = [math.hypot(x - est_poses[round(t, 6)][0], y - est_poses[round(t, 6)][1])
            for t, x, y, _ in poses if round(t, 6) in est_poses]
    rmse = math.sqrt(sum(g * g for g in gaps) / len(gaps))
    if not math.isclose(ape_rmse, rmse, rel_tol=1e-5, abs_tol=1e-9):
        sys.exit(f'evo_ape rmse {ape_rmse} against {rmse} computed from the files')


if __name__ == '__main__':
    main()
