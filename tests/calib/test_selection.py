"""Candidate pool, exchange selection and predicted plan accuracy (issue 12)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from calib.cell import cell_from_dict, default_cell
from calib.errors import InputError
from calib.ik import robconf
from calib.model import PAPER_PARAMETERS
from calib.observability import blocks, column_scale, evaluate, information, target_configurations
from calib.plan import admissible, calibration_plan
from calib.selection import (candidate_pool, combine_filters, exchange, expected_max, limits_filter, select_indices,
                             select_plan)

CELL = default_cell()


@pytest.fixture(scope="module")
def pool():
    return candidate_pool(CELL, 600, seed=3)


def test_pool_reaches_every_ball_in_the_cone_and_several_robconfs(pool):
    assert len(pool) == 600 and [int(np.sum(pool.ball == b)) for b in (1, 2, 3)] == [200, 200, 200]
    assert admissible(CELL.model, pool.q).all()
    from calib.model import fk
    T = fk(CELL.model, pool.q)
    assert np.allclose(T[:, :3, 3], CELL.ball_centres[pool.ball - 1], atol=1e-6)
    body = T[:, :3, :3] @ (-np.ones(3) / np.sqrt(3))
    assert np.degrees(np.arccos(np.clip(body[:, 2], -1, 1))).max() <= 45.0 + 1e-6
    assert len({tuple(c) for c in robconf(CELL.model, pool.q)[:, 3:]}) >= 2  # more than one cfx


def test_pool_is_seeded_and_the_filter_is_pluggable():
    a, b = candidate_pool(CELL, 90, seed=5), candidate_pool(CELL, 90, seed=5)
    assert np.array_equal(a.q, b.q)

    def no_negative_q1(cell, ball, q):
        ok = q[:, 0] >= 0
        return ok, np.where(ok, "", "q1 < 0")

    p = candidate_pool(CELL, 90, seed=5, feasibility=combine_filters(limits_filter, no_negative_q1))
    assert (p.q[:, 0] >= 0).all() and p.rejected.get("q1 < 0", 0) > 0


def test_rank_three_exchange_matches_a_direct_recomputation(pool):
    A = blocks(CELL, pool.q, PAPER_PARAMETERS)
    A = A / column_scale(A)
    sel = exchange(A, 20, rng=np.random.default_rng(0))
    assert sel.size == 20 and np.unique(sel).size == 20
    logdet = np.linalg.slogdet(information(A[sel]))[1]
    # A local optimum: no single swap of a selected for an unselected candidate improves it much.
    rng = np.random.default_rng(1)
    for _ in range(30):
        i, j = rng.choice(sel), rng.choice(np.setdiff1d(np.arange(len(pool)), sel))
        swapped = np.where(sel == i, j, sel)
        assert np.linalg.slogdet(information(A[swapped]))[1] <= logdet + 1e-6
    # Better than random designs of the same size.
    rand = [np.linalg.slogdet(information(A[rng.choice(len(pool), 20, replace=False)]))[1] for _ in range(20)]
    assert logdet > max(rand)


def test_selected_plans_predict_smaller_errors_than_random(pool):
    tq = target_configurations(CELL, 150, seed=2)
    got = {}
    for crit in ("random", "d-optimal", "target"):
        idx = select_indices(CELL, pool, 36, crit, seed=0, n_target=150)
        assert np.unique(idx).size == 36
        got[crit] = evaluate(CELL, pool.q[idx], target_q=tq, n_workspace=50).target
    assert got["d-optimal"]["max_mm"] < 0.7 * got["random"]["max_mm"]
    assert got["target"]["mean_mm"] < got["random"]["mean_mm"]
    assert np.array_equal(select_indices(CELL, pool, 36, "target", seed=0, n_target=150),
                          select_indices(CELL, pool, 36, "target", seed=0, n_target=150))


def test_expected_max_is_the_median_of_each_validation_sized_sets_largest_error():
    # The score judges the max over sets of the validation's size (100), not over the whole
    # sample, whose few extreme points would rule it (issue 11).
    rng = np.random.default_rng(4)
    T, P, D = 250, 5, 40
    B = rng.normal(size=(T, 3, P))
    B[7] *= 30.0  # one extreme target point, in the first set
    L = np.linalg.cholesky(np.cov(rng.normal(size=(P, 3 * P))))
    z = rng.standard_normal((D, P))
    err = np.array([[np.linalg.norm(B[t] @ (L @ z[d])) for d in range(D)] for t in range(T)])  # (T, D)
    by_set = [err[k * 100:(k + 1) * 100].max(axis=0) for k in range(2)]  # the last 50 are left out
    assert expected_max(B, L, z, 100) == pytest.approx(float(np.median(np.concatenate(by_set))))
    assert expected_max(B, L, z, 100) < 0.8 * float(np.median(err.max(axis=0)))
    # a sample smaller than a set is one set: the max over all of it
    assert expected_max(B, L, z, 1000) == pytest.approx(float(np.median(err.max(axis=0))))


def test_select_plan_orders_by_ball_and_refuses_too_few(pool):
    plan = select_plan(CELL, pool, 33, "d-optimal", seed=0, n_target=100)
    assert list(plan.ball) == sorted(plan.ball) and list(plan.config) == list(range(1, 34))
    with pytest.raises(InputError, match="need at least 11"):
        select_indices(CELL, pool, 10, "d-optimal")
    with pytest.raises(InputError, match="unknown criterion"):
        select_indices(CELL, pool, 30, "best")


def test_evaluation_reports_rank_deficiency_and_poorly_observed_parameters():
    plan = calibration_plan(CELL, 15, seed=1)
    ev = evaluate(CELL, plan.q, n_target=60, n_workspace=60)
    assert ev.rank == 31 and np.isfinite(ev.condition_number)
    assert 0 < ev.target["mean_mm"] <= ev.target["max_mm"]
    assert ev.poorly_observed and all(ev.vif[n] > 100 for n in ev.poorly_observed)
    # Halving the noise halves every predicted σ.
    half = evaluate(CELL, plan.q, noise_mm=0.0125, n_target=60, n_workspace=60)
    assert half.target["max_mm"] == pytest.approx(ev.target["max_mm"] / 2)
    one_ball = evaluate(CELL, plan.q[plan.ball == 1], n_target=20, n_workspace=20)
    assert one_ball.rank < 31 and one_ball.target["max_mm"] == float("inf")


def test_target_table_of_the_cell():
    c = cell_from_dict({"target": {"centre": [100.0, 50.0, 80.0], "diameter": 300.0}})
    centre, r = c.target_sphere
    assert centre.tolist() == [100.0, 50.0, 80.0] and r == 150.0
    centre, r = CELL.target_sphere
    assert np.allclose(centre, CELL.ball_centroid) and r == 200.0
    for bad, msg in (({"diameter": -1.0}, "diameter: must be > 0"), ({"centre": [1.0, 2.0]}, r"centre: expected \[x, y, z\]")):
        with pytest.raises(InputError, match=msg):
            cell_from_dict({"target": bad})


def test_cli_plan_select_and_evaluate(tmp_path, capsys):
    from calib.cell import cell_to_toml
    from calib.cli import main
    from calib.observability import evaluate_plan
    from calib.plan import read_plan

    c = tmp_path / "cell.toml"
    c.write_text(cell_to_toml(CELL) + "\n[target]\ndiameter = 300.0\n", encoding="utf-8")
    out = tmp_path / "sel.csv"
    assert main(["plan", str(c), "--select", "d-optimal", "--pool", "150", "-n", "24", "--seed", "4", "--reference-every", "0",
                 "-o", str(out)]) == 0
    p = read_plan(out, CELL.model.joint_limits)
    from calib.collision import scene_for_cell
    from calib.safeplan import calibration_pool

    pool = calibration_pool(CELL, scene_for_cell(CELL), 150, seed=4)  # the collision-screened pool
    wrapped = lambda q: np.c_[q[:, :5], (q[:, 5] + 180.0) % 360.0 - 180.0]  # the route may turn axis 6 by 360°
    assert len(p) == 24 and all(np.abs(wrapped(pool.q) - wrapped(q[None])).max(axis=1).min() < 1e-5 for q in p.q)
    capsys.readouterr()
    assert main(["plan", "--check", str(out), str(c)]) == 0  # no collision in any move
    assert "smallest clearance" in capsys.readouterr().out
    rnd = tmp_path / "rnd.csv"
    assert main(["plan", str(c), "--per-ball", "8", "--seed", "4", "-o", str(rnd)]) == 0
    capsys.readouterr()
    assert main(["plan", "--evaluate", str(out), str(c)]) == 0
    text = capsys.readouterr().out
    assert "condition number of the scaled Jacobian" in text and "target sphere (n=400)" in text
    ev_sel = evaluate_plan(dataclasses.replace(CELL, target={"diameter": 300.0}), p)
    assert f"max {ev_sel.target['max_mm']:.4f} mm" in text
    assert main(["plan", "--evaluate", str(rnd), str(c), "--noise", "0.01"]) == 0
    assert "noise σ 0.01 mm" in capsys.readouterr().out


@pytest.mark.parametrize("args, match", [
    (["--select", "target", "--pool", "20", "-n", "30"], "cannot select 30 configurations from a pool of 20 (--pool)"),
    (["--select", "random", "--pool", "100"], "--pool and -n belong to --select"),
    (["--select", "target", "--per-ball", "5", "-n", "30"], "either -n (total) or --per-ball"),
    (["--validation", "--workspace", "-n", "5", "--select", "target"], "belong to calibration plans"),
    (["--noise", "0.1"], "--noise belongs to --evaluate"),
    (["--evaluate", "{missing}"], "missing.csv"),
    (["--evaluate", "{plan}", "--noise", "-1"], "--noise must be a positive number"),
])
def test_cli_plan_select_bad_arguments(tmp_path, capsys, args, match):
    from calib.cell import cell_to_toml
    from calib.cli import main

    c = tmp_path / "cell.toml"
    c.write_text(cell_to_toml(CELL), encoding="utf-8")
    plan = tmp_path / "plan.csv"
    plan.write_text("config,ball,q1,q2,q3,q4,q5,q6\n1,1,0,0,0,0,30,0\n", encoding="utf-8")
    args = [a.format(missing=tmp_path / "missing.csv", plan=plan) for a in args]
    out = tmp_path / "p.csv"
    extra = [] if "--evaluate" in args else ["-o", str(out)]
    assert main(["plan", str(c)] + extra + args) == 1
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1 and "Traceback" not in err and not out.exists()


def test_simulation_with_a_selected_plan_shares_the_seed_draws():
    from calib.app.simulate import run_simulation, simulation_plan

    pool = candidate_pool(CELL, 300, seed=0)
    plan = simulation_plan(CELL, 2, "target", 36, candidates=pool)
    sim = run_simulation(CELL, seed=2, plan=plan, n_target=30, n_workspace=30)
    base = run_simulation(CELL, seed=2, per_ball=12, n_target=30, n_workspace=30)
    assert sim.plan is plan and np.array_equal(sim.errors["target"]["before"], base.errors["target"]["before"])
    assert sim.stats()["target"]["after"]["max"] < base.stats()["target"]["after"]["max"]
    # random plans share n over the balls, the first n mod N one more (any n ≥ N)
    assert np.bincount(simulation_plan(CELL, 0, "random", 31).ball).tolist() == [0, 11, 10, 10]
    with pytest.raises(InputError, match="at least one configuration per ball"):
        simulation_plan(CELL, 0, "random", 2)


def test_cli_simulate_select_options(capsys):
    from calib.cli import main

    assert main(["simulate", "--pool", "100"]) == 1
    assert "--pool belongs to --select" in capsys.readouterr().err
    assert main(["simulate", "--select", "target", "--pool", "10"]) == 1
    assert "from a pool of 10 (--pool)" in capsys.readouterr().err


def test_simulation_plan_with_the_cell_geometry_passes_the_plan_check():
    """With a collision scene the study's selected plan is the campaign `trical plan` writes:
    from the screened pool, routed, and `trical plan --check` finds nothing (it used to be the
    bare selection from a pose-only pool: no via-points, moves into the platform), with the
    target poses on the balls for the simulated measurements."""
    from calib.app.simulate import simulation_plan
    from calib.collision import scene_for_cell
    from calib.model import fk
    from calib.safeplan import calibration_pool, check_plan

    scene = scene_for_cell(CELL)
    pool = calibration_pool(CELL, scene, 120, seed=4)
    plan = simulation_plan(CELL, 4, "target", 12, candidates=pool, scene=scene)
    assert len(plan) == 12 and plan.via is not None and len(plan.via) == 12
    assert check_plan(scene, plan, CELL.probe["max_step"]).violations == []
    assert np.allclose(plan.T_world_tool[:, :3, 3], CELL.ball_centres[plan.ball - 1], atol=1e-6)
    assert np.allclose(fk(CELL.model, plan.q)[:, :3, 3], plan.T_world_tool[:, :3, 3])
