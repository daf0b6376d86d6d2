"""Which collision constraint costs a selected plan its accuracy (a study, not the product).

    python benchmarks/geometry_cost.py [--seeds 0,1] [--draws 8000] [--pool 2000] [--n 45]

Per seed: a limits-only candidate pool (`--draws`, calib.selection.candidate_pool) and, for each
candidate, every static check of the planner's screen (calib.safeplan.rows_screen: the probe
pose, the lift point, 26 samples of the way up (calib.route.way_up_samples), the ends of the 14 extreme probing corrections;
on the planning scene, clearance + model margin) split by what fails: the IK of the retract/knee/lift
points and of the corrections, and the clearance by body pair — the device against the probed
ball and its stem, against the other balls and stems, against the plate; the arm's links against
the platform (balls, stems, plate); the floor; the arm against itself. Then for each constraint
X the candidates that pass everything but X ("relax X"), `--pool` of them at random, the target
selection of n, and its covariance-predicted target-sphere error (σ = 0.025 mm): the max as the
study measures it (median over parameter-error draws of the max over 100 target configurations,
averaged over 6 such sets) and the RMS. Also: everything at the plain clearance (no model margin),
no clearance at all (IK only) and no geometry. Printed with what the optimum uses: the device's
tilt from +z, the spread of joints 2, 3, 5, the robconfs, the rows per ball. The swept moves are
not split (the product's pool is this screen; the final swept check refuses few).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
sys.path.insert(0, str(_HERE.parent))

import numpy as np  # noqa: E402

from calib.cell import default_cell  # noqa: E402
from calib.collision import clearances, planning_scene, point_segment, scene_for_cell  # noqa: E402
from calib.ik import solve_batch  # noqa: E402
from calib.model import fk  # noqa: E402
from calib.motion import _on_axis, corridor_radius  # noqa: E402
from calib.observability import blocks, column_scale, target_configurations  # noqa: E402
from calib.paramset import resolve  # noqa: E402
from calib.route import CORRECTION_DIRS, _probe_targets, stops, way_up_samples  # noqa: E402
from calib.selection import candidate_pool, select_indices, subpool  # noqa: E402

SIGMA = 0.025
BODY = -np.ones(3) / np.sqrt(3.0)


def _categories(scene, cl, contact) -> dict[str, np.ndarray]:
    """(S,) smallest distance per body-pair category of a Clearances on the planning scene."""
    nl = len(scene.geometry.links)
    names = np.array(scene.fixed_names)
    platform = (scene.ball_fixed > 0) | (names == "plate")
    fx = cl.fixed.copy()  # the planner's reading: device-platform pairs `model_margin` farther while probing
    fx[:, nl:, :] += scene.geometry.model_margin * ((np.asarray(contact)[:, None] != 0) & platform[None, :])[:, None, :]
    probed = scene.ball_fixed[None, :] == np.abs(np.asarray(contact))[:, None]
    other = (scene.ball_fixed[None, :] > 0) & ~probed
    dev, arm = fx[:, nl:, :].min(axis=1), fx[:, :nl, :].min(axis=1)
    inf = np.inf
    return {"device - probed ball/stem": np.where(probed, dev, inf).min(axis=1),
            "device - other balls/stems": np.where(other, dev, inf).min(axis=1),
            "device - plate": dev[:, names == "plate"].min(axis=1),
            "links - platform": arm[:, platform].min(axis=1),
            "floor": fx[:, :, names == "floor"].min(axis=(1, 2)),
            "arm - itself": cl.self_.min(axis=1) if cl.self_.size else np.full(len(contact), inf)}


def constraint_flags(scene, q, ball, max_step: float, need: float | None = None) -> dict[str, np.ndarray]:
    """(S,) pass flags per constraint over all of rows_screen's static evaluations."""
    scene = planning_scene(scene)
    need = scene.geometry.clearance if need is None else need
    S = len(q)
    flags: dict[str, np.ndarray] = {}

    def add(owner, cl, contact):
        for k, v in _categories(scene, cl, contact).items():
            ok = np.ones(S, bool)
            np.logical_and.at(ok, owner, v >= need)
            flags[k] = flags.get(k, np.ones(S, bool)) & ok

    add(np.arange(S), clearances(scene, q, ball), ball)
    st = stops(scene, q, ball)
    out = {"IK of the retract/lift points": st.ok.copy()}
    idx = np.flatnonzero(st.ok)
    add(idx, clearances(scene, st.lift[idx], np.zeros(idx.size, int)), np.zeros(idx.size, int))
    Q, at = way_up_samples(st, idx)  # as rows_screen samples the way up
    centre = np.array([st.corridor[k][1] for k in idx]).reshape(-1, 3)[at]
    top = np.array([st.corridor[k][2] for k in idx]).reshape(-1, 3)[at]
    body = np.array([st.corridor[k][3] for k in idx]).reshape(-1, 3)[at]
    TQ = fk(scene.model, Q)
    radius = corridor_radius(scene, max_step + 1e-6)
    inside = (point_segment(TQ[:, :3, 3], centre, top) <= radius) & _on_axis(TQ[:, :3, 3], TQ[:, :3, :3], centre,
                                                                               body, radius)
    contact = np.where(inside, np.array([st.corridor[k][0] for k in idx], dtype=int)[at], 0)
    add(idx[at], clearances(scene, Q, contact), contact)
    nd = len(CORRECTION_DIRS)
    near = np.repeat(q, nd, axis=0)
    qe, oke = solve_batch(scene.model, _probe_targets(scene, q, max_step, CORRECTION_DIRS), near)
    cb = -np.repeat(ball, nd)
    add(np.repeat(np.arange(S), nd), clearances(scene, np.where(oke[:, None], qe, near), cb), cb)
    out["IK of the probing corrections"] = oke.reshape(-1, nd).all(axis=1)
    out.update(flags)
    return out


def _predicted(cell, q, names, scale, target_sets, draws) -> tuple[float, float]:
    """Covariance-predicted target max (as the study measures it) and RMS, mm."""
    A = blocks(cell, q, names) / scale
    C = np.linalg.inv(np.einsum("nip,niq->pq", A, A))
    L = np.linalg.cholesky(C)
    mx, var = [], []
    for B in target_sets:
        Bf = B.reshape(-1, len(names))
        e = (Bf @ (L @ draws.T)).reshape(B.shape[0], 3, -1)
        mx.append(np.median(np.sqrt(np.sum(e**2, axis=1)).max(axis=0)))
        var.append(np.sum((Bf @ C) * Bf, axis=1))
    return SIGMA * float(np.mean(mx)), SIGMA * float(np.sqrt(np.mean(np.concatenate(var)) * 3))


def _describe(pool, idx) -> str:
    q = pool.q[idx]
    w = pool.T_world_tool[idx, :3, :3] @ BODY
    tilt = np.degrees(np.arccos(np.clip(w[:, 2], -1.0, 1.0)))
    confs = len({tuple(c) for c in pool.conf[idx].tolist()})
    balls = "/".join(str(int(np.sum(pool.ball[idx] == b))) for b in sorted(set(pool.ball.tolist())))
    return (f"{np.median(tilt):>5.0f} {q[:, 1].std():>6.0f} {q[:, 2].std():>6.0f} {q[:, 4].std():>6.0f} "
            f"{confs:>6} {balls:>9}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0", help="comma-separated seeds (default 0)")
    ap.add_argument("--draws", type=int, default=8000, help="limits-only candidates drawn (default 8000)")
    ap.add_argument("--pool", type=int, default=2000, help="candidates each selection chooses from (default 2000)")
    ap.add_argument("--n", type=int, default=45, help="rows selected (default 45)")
    args = ap.parse_args(argv)
    cell = default_cell()
    scene = scene_for_cell(cell)
    max_step = cell.probe["max_step"]
    t0 = time.perf_counter()
    for seed in [int(s) for s in args.seeds.split(",") if s.strip()]:
        pool = candidate_pool(cell, args.draws, seed=1000 + seed)
        flags = constraint_flags(scene, pool.q, pool.ball, max_step)
        plain = constraint_flags(scene, pool.q, pool.ball, max_step, need=scene.geometry.clearance)
        allok = np.all(list(flags.values()), axis=0)
        print(f"seed {seed}: {len(pool)} limits-only candidates, {allok.sum()} pass every check "
              f"({time.perf_counter() - t0:.0f} s)")
        print(f"  {'constraint':<32}{'pass':>7}{'sole failure':>14}")
        for k, v in flags.items():
            others = np.all([flags[j] for j in flags if j != k], axis=0)
            print(f"  {k:<32}{v.mean():>7.3f}{np.mean(~v & others):>14.3f}")
        names = resolve(None, cell.model, pool.q).names
        scale = column_scale(blocks(cell, pool.q, names))
        sets = [blocks(cell, target_configurations(cell, 100, seed=1000 + k), names) / scale for k in range(6)]
        draws = np.random.default_rng(5).standard_normal((200, len(names)))
        cases = {"no geometry": np.ones(len(pool), bool), "every constraint (the product's screen)": allok}
        for k in flags:
            cases[f"relax {k}"] = np.all([flags[j] for j in flags if j != k], axis=0)
        cases["clearance without the model margin (10 mm)"] = np.all(list(plain.values()), axis=0)
        cases["no clearance (IK only)"] = flags["IK of the retract/lift points"] & flags["IK of the probing corrections"]
        rng = np.random.default_rng(seed)
        print(f"  {'candidates':<42}{'kept':>6}{'pred max':>9}{'pred RMS':>9}  tilt° sd(q2) sd(q3) sd(q5) confs balls")
        for label, mask in cases.items():
            where = np.flatnonzero(mask)
            if where.size <= args.n:
                print(f"  {label:<42}{where.size:>6}  (too few for {args.n})")
                continue
            sp = subpool(pool, np.sort(rng.choice(where, min(args.pool, where.size), replace=False)))
            idx = select_indices(cell, sp, args.n, "target", seed=seed)
            mx, rms = _predicted(cell, sp.q[idx], names, scale, sets, draws)
            print(f"  {label:<42}{where.size:>6}{mx:>9.4f}{rms:>9.4f}  {_describe(sp, idx)}", flush=True)
    print(f"({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
