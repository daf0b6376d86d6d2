"""The demo's predicted share of target-sphere max ≤ 0.010 mm, by pool size, n and selection settings (issue 11).

    python benchmarks/plan_share.py [--seeds 0,1] [--pool 675,2000,4000] [--n 45] [--rounds 3]
                                    [--n-target 400] [--samples 6] [--draws 40]

For each seed and pool size: the collision-free pool of `trical plan` (calib.safeplan.calibration_pool,
timed), then for each n the `target` selection (calib.selection.select_indices with --rounds
reweighting rounds and an --n-target target sample, timed), ordered for travel with the cell's
reference re-probes, and its first-order predicted target-sphere max under the demo's error model
(calib.app.demo_accuracy.predicted_max: white scatter + ball radius and zero-point errors, drift
identified) over --samples validation target sets × --draws error draws: median, 90th percentile
and the share ≤ 0.010 mm. The swept-move final check and the routing of `trical plan` are left
out (they replace a few selected rows and reorder them; see benchmarks/demo_seeds.py for whole demos).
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

from calib.app.demo_accuracy import predicted_max  # noqa: E402
from calib.app.simulate import validation_sets  # noqa: E402
from calib.cell import default_cell  # noqa: E402
from calib.collision import scene_for_cell  # noqa: E402
from calib.drift import reference_every, with_reference_rows  # noqa: E402
from calib.safeplan import calibration_pool  # noqa: E402
from calib.selection import order_for_travel, plan_from_pool, select_indices  # noqa: E402


def _ints(text: str) -> list[int]:
    return [int(s) for s in text.split(",") if s.strip()]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,1", help="comma-separated plan seeds (default 0,1)")
    ap.add_argument("--pool", default="675,2000,4000", help="comma-separated pool sizes (default 675,2000,4000)")
    ap.add_argument("--n", default="45", help="comma-separated numbers of selected rows (default 45)")
    ap.add_argument("--rounds", type=int, default=3, help="reweighting rounds of the selection (default 3)")
    ap.add_argument("--n-target", type=int, default=400, help="target sample of the selection (default 400)")
    ap.add_argument("--samples", type=int, default=6, help="validation target sets of 100 (default 6)")
    ap.add_argument("--draws", type=int, default=40, help="error draws per validation set (default 40)")
    args = ap.parse_args(argv)
    cell = default_cell()
    scene = scene_for_cell(cell)
    every = reference_every(cell)
    sets = [validation_sets(cell, seed=s, n_target=100, n_workspace=1)["target"].q for s in range(args.samples)]
    shares: dict[tuple[int, int], list[float]] = {}
    for seed in _ints(args.seeds):
        for size in _ints(args.pool):
            t = time.perf_counter()
            pool = calibration_pool(cell, scene, size, seed)
            t_pool = time.perf_counter() - t
            for n in _ints(args.n):
                t = time.perf_counter()
                idx = select_indices(cell, pool, n, "target", seed=seed, n_target=args.n_target,
                                     reweight_rounds=args.rounds)
                t_sel = time.perf_counter() - t
                plan = with_reference_rows(plan_from_pool(pool, order_for_travel(pool, idx)), every)
                r = predicted_max(cell, plan.q, plan.ball, sets, drift=True, draws=args.draws)
                shares.setdefault((size, n), []).append(r.share_within)
                print(f"seed {seed} pool {size} ({t_pool:.1f} s) n {n}: select {t_sel:.1f} s, predicted max "
                      f"median {r.median:.4f} p90 {r.p90:.4f} mm, share <= {r.limit:.3f}: {r.share_within:.2f}",
                      flush=True)
    for (size, n), v in shares.items():
        print(f"pool {size} n {n} (rounds {args.rounds}, n_target {args.n_target}): mean share {np.mean(v):.3f} "
              f"over {len(v)} seeds")
    return 0


if __name__ == "__main__":
    sys.exit(main())
