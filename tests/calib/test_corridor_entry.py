"""Regression (issue 11, random cell 0): the way down from the lift point to the retract point
(a MoveAbsJ) came into ball 3's corridor from the side on a turned device. The planner exempted
the tips wherever the TCP was within max_step of the planned pose's body segment and passed
the move at 10.2 mm; the independent swept check, which follows the device's current axis,
found the tips 7.8 mm from ball 3 in the demo's trace (TriCal.mod line 236)."""
import sys
from pathlib import Path

import numpy as np
import pytest

from calib.cell import cell_from_dict, cell_to_toml
from calib.collision import scene_for_cell
from calib.motion import check_moves, reach_bounds
from calib.ik import solve_batch
from calib.model import fk
from calib.route import Stops, body_world, lift_distance, stops, transfer_moves

sys.path.insert(0, str(Path(__file__).resolve().parent))

import swept_check as sw  # noqa: E402
from cellgen import random_cell_table  # noqa: E402

# The demo's setup of random cell 0 (its cell.toml: base and tool as `trical setup` found them)
# and the campaign row whose approach it was (trace row 181, ball 3).
SETUP_BASE = {"x0": -206.97816596285912, "y0": -48.75882200451918, "z0": -302.17282355992774,
              "alpha0": 29.22124766544017, "beta0": 0.9467498449735418, "phi0": 1.8179285793388722}
SETUP_TOOL = {"x_tool": 148.4000091804564, "y_tool": 2.7247028757771545, "z_tool": 121.59037329923729,
              "alpha_tool": 0.0, "beta_tool": 90.0, "phi_tool": 0.0}
Q_ROW = np.array([-9.963, 23.643999, 7.466, -92.114998, -98.921997, 46.521])
BALL = 3


@pytest.fixture(scope="module")
def setup_cell():
    table = random_cell_table(0)
    table["base"], table["tool"] = dict(SETUP_BASE), dict(SETUP_TOOL)
    return cell_from_dict(table)


def _along_body_stops(scene, q, ball):
    """The stops as they were then: the lift point up the body to the safe height (no knee: the
    knee is the lift point), the corridor up to it."""
    T = fk(scene.model, q)
    w = body_world(scene, T)
    lift = lift_distance(scene, w)
    T2 = T.copy()
    T2[:, :3, 3] += lift[:, None] * w
    ql, ok = solve_batch(scene.model, T2, q)
    st = stops(scene, q, ball)
    c = st.corridor[0]
    return Stops(st.retract, ql, [(c[0], c[1], c[1] + (lift[0] + 1.0) * w[0], c[3])], st.ok & ok, ql)


@pytest.fixture(scope="module")
def way_down(setup_cell):
    scene = scene_for_cell(setup_cell)
    st = _along_body_stops(scene, Q_ROW[None], np.array([BALL]))
    assert st.ok[0]
    step = setup_cell.probe["max_step"]
    return scene, st, transfer_moves(scene, 1, [st.lift[0], st.retract[0]], [st.corridor[0]], step + 1e-6,
                                     reach_bounds(scene))[0]


def test_planned_segment_alone_passed_the_move(way_down):
    scene, st, move = way_down
    old = move.__class__(move.kind, move.config, move.instruction, move.q, None, (st.corridor[0][:3],), move.radius)
    assert check_moves(scene, [old])[0].clearance >= scene.geometry.clearance  # what the planner accepted


def test_planner_now_checks_the_tips_where_the_device_comes_in_turned(way_down):
    scene, _, move = way_down
    c = check_moves(scene, [move])[0]
    assert c.clearance < scene.geometry.clearance
    assert c.bodies == ("tips", f"ball {BALL}")


def test_the_independent_check_on_the_true_robot_finds_the_tips_too_close(way_down, tmp_path):
    # the simulated robot of that demo (its truth.json) in the cell as generated
    from calib.model import load_model

    scene, _, move = way_down
    path = tmp_path / "cell0.toml"
    path.write_text(cell_to_toml(cell_from_dict(random_cell_table(0))), encoding="utf-8")
    truth = load_model(Path(__file__).resolve().parent / "data" / "random_cell0_truth.json")
    d, k = sw.sample_clearance(sw.load_check_cell(path, truth), move.q)
    assert d.min() < scene.geometry.clearance


def test_the_way_down_through_the_knee_keeps_the_clearance_there(setup_cell):
    # the same row today: lift point, knee (where the tips have cleared the ball), retract point
    scene = scene_for_cell(setup_cell)
    st = stops(scene, Q_ROW[None], np.array([BALL]))
    assert st.ok[0] and len(st.down(0)) == 2
    legs = transfer_moves(scene, 1, st.down(0) + [st.retract[0]], [st.corridor[0]],
                          setup_cell.probe["max_step"] + 1e-6, reach_bounds(scene))
    assert min(c.clearance for c in check_moves(scene, legs)) >= scene.geometry.clearance
