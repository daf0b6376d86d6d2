"""The independent swept check of trace.csv (tests/calib/swept_check.py, issue 11): its
distances agree with calib.collision's, its sampling keeps the 1 mm rule, it interpolates a
MoveL on the straight line, and it finds a collision planted in a hand-made trace."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from calib.cell import cell_to_toml, default_cell

sys.path.insert(0, str(Path(__file__).resolve().parent))

import swept_check as sc  # noqa: E402
from cellgen import random_cell_table, write_random_cell  # noqa: E402

HEADER = "module,line,instruction,q1,q2,q3,q4,q5,q6,tcp_x,tcp_y,tcp_z\n"
Q0 = np.array([-40.0, -20.0, -20.0, 0.0, 60.0, 0.0])
Q1 = np.array([40.0, -20.0, -20.0, 0.0, 60.0, 0.0])


def _cell_file(tmp_path: Path, extra: str = "") -> Path:
    p = tmp_path / "cell.toml"
    p.write_text(cell_to_toml(default_cell()) + "\n[geometry]\nclearance = 10.0\n" + extra, encoding="utf-8")
    return p


def _trace(tmp_path: Path, rows: list[tuple[str, np.ndarray]]) -> Path:
    p = tmp_path / "trace.csv"
    body = "".join(f"{'operator' if i in ('start', 'jog') else 'T'},1,{i}," + ",".join(f"{x:.6f}" for x in q) + ",,,\n"
                   for i, q in rows)
    p.write_text(HEADER + body, encoding="utf-8")
    return p


def test_distances_agree_with_calib_collision(tmp_path):
    """Two implementations, one answer: random poses in a random cell with obstacles."""
    from calib.cell import load_cell
    from calib.collision import clearances, scene_for_cell

    path = write_random_cell(7, tmp_path / "cell7.toml")
    cell = sc.load_check_cell(path)
    scene = scene_for_cell(load_cell(path))
    rng = np.random.default_rng(1)
    lim = cell.model.joint_limits
    q = rng.uniform(lim[:, 0] * 0.8, lim[:, 1] * 0.8, (300, 6))
    mine, pair = sc.sample_clearance(cell, q)
    theirs = clearances(scene, q)
    far = np.min(np.linalg.norm(sc.tool_w(cell, q)[:, None, :3, 3] - cell.balls[None], axis=2), axis=1) > 60.0
    assert far.sum() > 200
    np.testing.assert_allclose(mine[far], theirs.min[far], atol=1e-3)
    names = sc.pair_names(cell)
    assert {names[k] for k in pair[far]} == {scene.pair_names[k] for k in theirs.pair[far]}


def test_joint_samples_move_no_body_point_more_than_1_mm(tmp_path):
    cell = sc.load_check_cell(_cell_file(tmp_path))
    R = sc.reach_radii(cell)
    Q = sc.joint_path(Q0, Q1 + [0, 20, -30, 90, -40, 120], R)
    a, b, _ = sc.capsule_ends(cell, Q)
    moved = np.maximum(np.linalg.norm(np.diff(a, axis=0), axis=2), np.linalg.norm(np.diff(b, axis=0), axis=2))
    assert moved.max() <= 1.0 and moved.max() > 0.2  # the bound holds and is not absurdly loose


def test_move_l_is_straight_with_slerped_orientation(tmp_path):
    cell = sc.load_check_cell(_cell_file(tmp_path))
    R = sc.reach_radii(cell)
    q1 = sc.ik_near(cell, (sc.tool_w(cell, Q0[None]) @ _shift([40.0, -30.0, 25.0]))[:1], Q0[None])[0]
    Q = sc.linear_path(cell, Q0, q1, R)
    p = sc.tool_w(cell, Q)[:, :3, 3]
    a, b = p[0], p[-1]
    assert sc.point_segment(p, a, b).max() < 1e-3  # on the line
    assert np.all(np.diff(np.linalg.norm(p - a, axis=1)) >= -1e-6)  # monotonic along it
    bound = np.sum(np.radians(np.abs(np.diff(Q, axis=0))) * R, axis=1)
    assert bound.max() <= 1.0


def _shift(v):
    T = np.eye(4)
    T[:3, 3] = v
    return T


def test_a_planted_obstacle_in_a_move_is_found_and_named(tmp_path):
    """A sphere where the TCP passes half way through a MoveAbsJ whose ends are clear."""
    plain = sc.load_check_cell(_cell_file(tmp_path))
    mid = sc.tool_w(plain, ((Q0 + Q1) / 2)[None])[0, :3, 3]
    trace = _trace(tmp_path, [("start", Q0), ("MoveAbsJ", Q1)])
    clean = sc.check_trace(plain, sc.read_trace(trace))
    assert clean.violations == [] and clean.worst.clearance >= 10.0
    c = ", ".join(f"{x:.3f}" for x in mid)
    cell = sc.load_check_cell(_cell_file(tmp_path, f'\n[[geometry.obstacle]]\nname = "planted"\nframe = "W"\n'
                                                   f'sphere = {{ centre = [{c}], radius = 15.0 }}\n'))
    res = sc.check_trace(cell, sc.read_trace(trace))
    (v,) = res.violations
    assert v.instruction == "MoveAbsJ" and v.row == 3 and "planted" in v.bodies
    assert v.clearance < -15.0 and 0.3 < v.fraction < 0.7
    # a jog is not a move: the same motion made by the operator is not checked
    jogged = sc.check_trace(cell, sc.read_trace(_trace(tmp_path, [("start", Q0), ("jog", Q1), ("MoveAbsJ", Q1)])))
    assert jogged.violations == []


def test_random_cells_are_seeded_and_valid(tmp_path):
    from calib.cell import load_cell

    assert random_cell_table(3) == random_cell_table(3)
    for k in range(3):
        cell = load_cell(write_random_cell(k, tmp_path / f"c{k}.toml"))
        assert 1 <= len(cell.geometry.obstacles) <= 4


def test_approach_directions_other_than_the_body_are_corridors_when_given(tmp_path):
    """TriCalRepeat comes onto a ball along −(2,1,1)/√6 too (inside the open octant): the contact
    zone in that corridor is the approach, not a collision, once --approach names it."""
    from calib.cell import default_cell
    from calib.collision import scene_for_cell
    from calib.plan import calibration_plan
    from calib.repeatroute import direction_stops
    from calib.safeplan import acceptor

    cellobj = default_cell()
    scene = scene_for_cell(cellobj)
    plan = calibration_plan(cellobj, per_ball=1, seed=1, accept=acceptor(scene, cellobj.probe["max_step"]))
    st = direction_stops(scene, plan.q[:1], plan.ball[:1], 1)
    rows = sc.read_trace(_trace(tmp_path, [("start", st.lift[0]), ("MoveAbsJ", st.knee[0]), ("MoveAbsJ", st.retract[0]),
                                           ("MoveAbsJ", plan.q[0])]))
    bare = sc.check_trace(sc.load_check_cell(_cell_file(tmp_path)), rows)
    assert [m.bodies for m in bare.violations] == [("tips", f"ball {plan.ball[0]}")]
    given = sc.check_trace(sc.load_check_cell(_cell_file(tmp_path), approach=[(-2, -1, -1)]), rows)
    assert given.violations == []
