"""The way up from a ball (docs/conventions.md §11): from the retract point up the device body
to the knee, then straight up in {W} to the lift point. Regression (issue 11): up the body all
the way to `safe_height` (up to 5 × safe_height along a tilted axis) the arm swept far through
the cell, and tilted approaches the identification needs were refused."""
from dataclasses import replace

import numpy as np
import pytest

from calib.cell import default_cell
from calib.collision import planning_scene, scene_for_cell
from calib.model import fk
from calib.motion import check_moves, reach_bounds
from calib.route import body_world, knee_distance, stops, transfer_moves, way_up_samples
from calib.safeplan import check_plan, plan_check_module, rows_ok, safe_calibration_plan
from test_corridor_entry import _along_body_stops

# A candidate of the paper cell's pool (candidate_pool(cell, 600, seed=3) #449): ball 3, body
# 36° from vertical.
Q_TILTED = np.array([2.2562, 17.1065, 38.0504, -9.4423, -60.9342, -15.6708])
BALL = 3
STEP = 5.0


@pytest.fixture(scope="module")
def scene():
    return scene_for_cell(default_cell())


def _along_body_way_up(scene, q, ball):
    """The way up as it was: one MoveAbsJ from the retract point to the pose `lift_distance` up
    the body, the corridor up to it (test_corridor_entry's stops as they were)."""
    st = _along_body_stops(scene, q[None], np.array([ball]))
    assert st.ok[0]
    return transfer_moves(scene, 1, [st.retract[0], st.lift[0]], [st.corridor[0]], STEP + 1e-6, reach_bounds(scene))


def test_the_lift_point_is_straight_above_the_knee(scene):
    st = stops(scene, Q_TILTED[None], np.array([BALL]))
    assert st.ok[0] and len(st.up(0)) == 2 and len(st.down(0)) == 2
    T, Tk, Tl = (fk(scene.model, x[None])[0] for x in (Q_TILTED, st.knee[0], st.lift[0]))
    w = body_world(scene, T[None])[0]
    np.testing.assert_allclose(Tk[:3, 3], T[:3, 3] + knee_distance(scene) * w, atol=1e-6)
    np.testing.assert_allclose(Tl[:3, 3], Tk[:3, 3] + [0.0, 0.0, Tl[2, 3] - Tk[2, 3]], atol=1e-6)
    np.testing.assert_allclose(Tl[2, 3], T[2, 3] + scene.geometry.safe_height, atol=1e-6)
    np.testing.assert_allclose(Tl[:3, :3], T[:3, :3], atol=1e-9)  # the orientation kept
    np.testing.assert_allclose(st.corridor[0][2], T[:3, 3] + (knee_distance(scene) + 1.0) * w, atol=1e-6)


def test_the_knee_is_where_the_contact_zone_clears_its_ball(scene):
    g = scene.geometry
    # the default contact zone: a 20 mm sphere about the TCP; the ball 6.35 mm
    assert knee_distance(scene) - 20.0 - g.ball_radius >= g.clearance + g.model_margin + 1.0
    assert knee_distance(scene) - 0.5 - 20.0 - g.ball_radius < g.clearance + g.model_margin + 1.0
    assert knee_distance(planning_scene(scene)) == knee_distance(scene)  # one corridor for both


def test_a_body_pointing_up_needs_no_knee(scene):
    # where the knee is already safe_height above the ball the lift point is up the body
    T = fk(scene.model, Q_TILTED[None])
    w = body_world(scene, T)
    low = replace(scene, geometry=replace(scene.geometry, safe_height=0.5 * knee_distance(scene) * w[0, 2]))
    st = stops(low, Q_TILTED[None], np.array([BALL]))
    assert len(st.up(0)) == 1


def test_a_tilted_approach_is_admitted_that_the_way_up_the_body_refused(scene):
    plan_scene = planning_scene(scene)
    old = check_moves(plan_scene, _along_body_way_up(plan_scene, Q_TILTED, BALL))
    assert min(c.clearance for c in old) < plan_scene.geometry.clearance
    assert rows_ok(scene, Q_TILTED[None], np.array([BALL]), STEP)[0]


@pytest.fixture(scope="module")
def small_plan():
    cell = default_cell()
    return cell, safe_calibration_plan(cell, select="random", per_ball=2, seed=1).plan


def test_every_move_of_a_plan_keeps_the_clearance_and_the_routes_pass_the_knees(scene, small_plan):
    cell, plan = small_plan
    check = check_plan(scene, plan, cell.probe["max_step"])
    assert check.violations == []
    st = stops(scene, plan.q, plan.ball)
    for k in range(1, len(plan)):
        v = plan.via[k]
        if plan.ball[k - 1] > 0:
            np.testing.assert_allclose(v[:2], np.array(st.up(k - 1)), atol=1e-9)  # up from the last ball
        if plan.ball[k] > 0:
            np.testing.assert_allclose(v[-2:], np.array(st.down(k)), atol=1e-9)  # down onto this one


def test_the_dry_run_module_makes_the_same_moves(scene, small_plan):
    _, plan = small_plan
    text = plan_check_module(scene, plan)
    n_via = sum(len(v) for v in plan.via)
    n_cal = int((plan.ball > 0).sum())
    assert text.count("MoveAbsJ ") == n_via + n_cal * 2 + int((plan.ball == 0).sum())


def test_the_screens_samples_of_the_way_up_pass_the_knee(scene):
    st = stops(scene, np.array([Q_TILTED, Q_TILTED]), np.array([BALL, BALL]))
    Q, at = way_up_samples(st, np.array([1]))
    assert Q.shape == (26, 6) and np.all(at == 0)  # 22 towards the knee, the knee, 3 towards the lift point
    assert np.sum(np.all(np.abs(Q - st.knee[1]) < 1e-9, axis=1)) == 1
    toward_knee = np.linalg.norm(Q[:23] - st.retract[1], axis=1)
    assert np.all(np.diff(toward_knee) > 0) and toward_knee[19] < 0.5 * toward_knee[22]  # densest near the ball
    d = st.lift[1] - st.knee[1]
    np.testing.assert_allclose(Q[23:], st.knee[1] + np.array([[0.25], [0.5], [0.75]]) * d, atol=1e-9)
