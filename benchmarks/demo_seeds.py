"""Does `trical demo` complete on every seed? One CLI run per seed, as a user runs it.

    python benchmarks/demo_seeds.py [--seeds 0-49] [--workdir DIR] [--per-ball 15] [--repeat-cycles 30] [--cell CELL.toml]
                                    [--explain] [--reuse]

Prints one line per seed (exit status, the first error line if any, the target-sphere max
error after calibration) and a summary: seeds failed, median and worst target-sphere max.
Targets (issue 11): every seed 0..49 completes; target-sphere max ≤ 0.010 mm.

--explain: per seed, what made the number (calib.app.demo_accuracy, first order): the part
from the device's systematic errors (ball radius errors, the zero-setting on the calibrator) and the rest
(stop scatter, noise); and for the seed's plan, the predicted distribution of the max under the
demo's error model over 10 validation samples (median, p90, share ≤ 0.010 mm), next to the same
selection from a collision-naive pool (joint limits only) — what the cell's geometry costs.
--reuse: a seed whose workdir already holds a finished demo is explained, not run again.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def seeds(text: str) -> list[int]:
    """'0-49' or '5,11,20' → the seeds."""
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def explain(wd: Path, seed: int, cell_path: str | None) -> None:
    """Print the seed's error split and its plan's predicted max (see the module doc)."""
    sys.path.insert(0, str(ROOT))
    from calib.app.demo_accuracy import error_split, predicted_max
    from calib.app.sim import DeviceSpec, SimulatedCell
    from calib.app.simulate import validation_sets
    from calib.cell import default_cell, load_cell
    from calib.drift import is_reference
    from calib.measurements import load_measurements
    from calib.model import load_model
    from calib.plan import validation_plan
    from calib.selection import candidate_pool, default_pool_size, select_indices

    nominal = load_cell(cell_path) if cell_path else default_cell()
    cell = load_cell(wd / "cell.toml")  # as the setup measured it: what the demo identified from
    world = SimulatedCell(load_model(wd / "truth.json"), nominal, DeviceSpec.from_cell(nominal), seed=seed)
    own = validation_sets(cell, seed=seed, n_target=100, n_workspace=1)["target"].q
    sp = error_split(wd, seed, cell, world, own)
    print(f"    split (first order, max {sp.linear:.4f}): device systematic {sp.systematic:.4f} "
          f"(zero-setting alone {sp.zero_point:.4f}), scatter and noise {sp.rest:.4f} (rms {sp.rest_rms:.4f}); "
          f"measurement error rms {sp.measurement_rms:.4f} per coordinate", flush=True)
    centre, radius = cell.target_sphere
    samples = [own] + [validation_plan(cell, 100, seed=10_000 + k, sphere=(centre, radius)).q for k in range(9)]
    meas = load_measurements(wd / "journal.jsonl")
    plan = predicted_max(cell, meas.q, meas.ball, samples, drift=int(is_reference(meas.config).sum()) >= 2)
    n = int((~is_reference(meas.config)).sum())
    pool = candidate_pool(cell, default_pool_size(n), seed=seed)
    idx = select_indices(cell, pool, n, "target" if 3 * n > 31 else "random", seed=seed)
    naive = predicted_max(cell, pool.q[idx], pool.ball[idx], samples, drift=False)
    print(f"    predicted for its plan ({meas.n} rows): median {plan.median:.4f}, p90 {plan.p90:.4f}, "
          f"share <= {plan.limit:g} mm {100 * plan.share_within:.0f} %; a collision-naive selection of {n}: "
          f"median {naive.median:.4f}, share {100 * naive.share_within:.0f} %", flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=seeds, default=seeds("0-49"))
    ap.add_argument("--workdir", default=None)
    ap.add_argument("--per-ball", type=int, default=15, help="trical demo --per-ball (default 15)")
    ap.add_argument("--repeat-cycles", type=int, default=30, help="trical demo --repeat-cycles (default 30)")
    ap.add_argument("--cell", default=None, help="trical demo --cell CELL.toml (default: the paper's cell)")
    ap.add_argument("--explain", action="store_true", help="split each seed's error and predict its plan's (see above)")
    ap.add_argument("--reuse", action="store_true", help="explain finished demos in --workdir instead of running them")
    args = ap.parse_args()
    base = Path(args.workdir or tempfile.mkdtemp(prefix="trical-seeds-"))
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    failed, maxima = [], {}
    for seed in args.seeds:
        wd = base / f"sd-{seed}"
        if args.reuse and (wd / "demo.json").exists():
            maxima[seed] = json.loads((wd / "demo.json").read_text())["errors"]["target"]["after"]["max"]
            print(f"seed {seed:>3}: reused {wd}, target-sphere max after {maxima[seed]:.4f} mm", flush=True)
            explain(wd, seed, args.cell)
            continue
        t0 = time.perf_counter()
        cmd = [sys.executable, "-m", "calib.cli", "demo", "--seed", str(seed), "--workdir", str(wd),
               "--per-ball", str(args.per_ball), "--repeat-cycles", str(args.repeat_cycles)]
        run = subprocess.run(cmd + (["--cell", args.cell] if args.cell else []), capture_output=True, text=True, env=env)
        wall = time.perf_counter() - t0
        if run.returncode != 0:
            failed.append(seed)
            err = (run.stderr.strip().splitlines() or ["?"])[-1]
            print(f"seed {seed:>3}: rc {run.returncode} in {wall:5.1f} s: {err}", flush=True)
            continue
        maxima[seed] = json.loads((wd / "demo.json").read_text())["errors"]["target"]["after"]["max"]
        print(f"seed {seed:>3}: ok in {wall:5.1f} s, target-sphere max after {maxima[seed]:.4f} mm", flush=True)
        if args.explain:
            explain(wd, seed, args.cell)
    print(f"{len(args.seeds) - len(failed)} of {len(args.seeds)} seeds completed"
          + (f"; failed: {failed}" if failed else ""))
    if maxima:
        worst = max(maxima, key=maxima.get)
        print(f"target-sphere max after calibration: median {statistics.median(maxima.values()):.4f} mm, "
              f"worst {maxima[worst]:.4f} mm (seed {worst})")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
