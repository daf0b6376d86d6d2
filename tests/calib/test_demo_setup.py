"""The demo's setup stage (issue 11): the simulated operator checks the setup's turns from the
pose the jog really leaves, exactly as the bridge will; the bridge's answer does not depend on
the machine's load; a failed demo leaves no bridge process behind."""
from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest

from calib.app.demo import demo_truth
from calib.app.demo_setup import first_probe_joints
from calib.app.sim import DeviceSpec, SimulatedCell, probe_in_python
from calib.cell import default_cell
from calib.collision import scene_for_cell
from calib.model import fk

#: The paper cell's first ball-1 pose of calibration_plan(per_ball=5, seed=0) (test_setup_turns).
TILTED = np.array([71.2118, 15.8692, 39.3045, 92.7235, -100.158, -54.5056])


def _children() -> list[int]:
    """Live child processes of this process (from /proc)."""
    me, out = os.getpid(), []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[1]) == me and fields[0] != "Z":
            out.append(int(d.name))
    return out


def test_first_probe_joints_are_where_the_closed_loop_ends():
    """From a jog 3 mm off the ball, the predicted first probe is where TriCal.mod's loop on the
    true robot (probe_in_python, with the scatter and the noise) ends, to a few µm."""
    cell = default_cell()
    truth = demo_truth(cell, 3)
    world = SimulatedCell(truth, cell, DeviceSpec.from_cell(cell), seed=3)
    controller = cell.model.replace(c=np.zeros(6))
    q_jog = world.jog_near_ball(1, TILTED, 3.0, 4.0)
    q0 = first_probe_joints(world, controller, q_jog, 0.010, 10)
    q_loop, r, moves = probe_in_python(world, controller, q_jog)
    assert moves >= 1
    p0, p_loop = fk(truth, q0[None])[0, :3, 3], fk(truth, q_loop[None])[0, :3, 3]
    assert np.linalg.norm(p0 - p_loop) < 0.02
    assert np.abs(q0 - q_loop).max() < 5e-3
    assert np.linalg.norm(p0 - world.balls[0]) < 0.02  # the true TCP on the ball
    # ... and not the nominal pose the operator aimed at: the bridge checks from here.
    assert np.abs(q0 - TILTED).max() > 0.05


def test_the_turns_do_not_depend_on_the_machines_load(monkeypatch):
    """The planner's bound counts the turns it sweeps, not seconds: a clock that runs 100 s per
    call (a loaded machine) gets the same served turns; max_checks=0 refuses saying so."""
    from calib.setupturns import NoClearTurn, plan_setup_turns

    scene = scene_for_cell(default_cell())
    calm = plan_setup_turns(scene, TILTED, 5.0)
    clock = iter(range(0, 10**9, 100))
    monkeypatch.setattr(time, "process_time", lambda: float(next(clock)))
    monkeypatch.setattr(time, "perf_counter", lambda: float(next(clock)))
    loaded = plan_setup_turns(scene, TILTED, 5.0)
    np.testing.assert_array_equal(loaded.angles, calm.angles)
    with pytest.raises(NoClearTurn, match=r"\(none found in 0 turns checked\): jog "):
        plan_setup_turns(scene, TILTED, 5.0, max_checks=0)


def test_setup_turns_check_the_campaigns_fourteen_correction_directions():
    """The probing corrections about every turned pose: ± each tool axis and the 8 diagonals,
    the directions the campaign planner checks (calib.route.CORRECTION_DIRS), not 6."""
    from calib.route import CORRECTION_DIRS
    from calib.setupturns import sequence_moves, turn_scene

    scene = turn_scene(scene_for_cell(default_cell()), TILTED)
    (moves, why, _), = sequence_moves(scene, TILTED, np.array([[[10.0, 0.0, 0.0]]]), 5.0)
    assert not why
    corrections = [m for m in moves if m.kind == "setup turn 1 probing correction"]
    assert len(corrections) == len(CORRECTION_DIRS) == 14
    T0 = fk(scene.model, corrections[0].q[:1])[0]
    ends = np.array([fk(scene.model, m.q[-1:])[0, :3, 3] for m in corrections]) - T0[:3, 3]
    np.testing.assert_allclose(np.linalg.norm(ends, axis=1), 5.0, atol=0.05)
    tool = ends @ T0[:3, :3] / 5.0  # the directions in the tool frame
    np.testing.assert_allclose(tool, CORRECTION_DIRS, atol=0.02)


def test_a_failed_demo_leaves_no_bridge_running(tmp_path, monkeypatch):
    """A demo whose setup cannot start (no pose on ball 1 gets turns from the bridge) fails
    with a clear error and leaves no child process (the bridge) behind."""
    import calib.setupturns as st
    from calib.app import demo_setup
    from calib.app.demo import DemoError, run_demo

    def refuse(*args, **kwargs):
        raise st.NoClearTurn("no clear turn from this pose: jog the body to another side of ball 1")

    monkeypatch.setattr(st, "plan_setup_turns", refuse)
    monkeypatch.setattr(demo_setup, "_ball_candidates", lambda cell, ball, rng, scene: TILTED[None])
    before = set(_children())
    with pytest.raises(DemoError, match="none of 1 poses on ball 1 leaves room for the setup's turns"):
        run_demo(tmp_path / "wd", seed=1, per_ball=4, n_target=5, n_workspace=5, out=lambda s: None, repeat_cycles=1)
    deadline = time.monotonic() + 5.0
    while set(_children()) - before and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not set(_children()) - before


@pytest.fixture(scope="module")
def started(tmp_path_factory):
    """The paper cell with [repeatability] start = START (clear, not the default) and a
    hand-made repeatability plan of two rows without via-points."""
    from calib.cell import cell_to_toml, load_cell
    from calib.plan import Plan
    from calib.repeatability import repeatability_plan

    p = tmp_path_factory.mktemp("start") / "cell.toml"
    p.write_text(cell_to_toml(default_cell()) + f"\n[repeatability]\nstart = {START}\n", encoding="utf-8")
    cell = load_cell(p)
    made = repeatability_plan(cell, cycles=2, seed=1)
    plan = Plan(made.config[:2], made.ball[:2], made.q[:2], kind="repeatability")
    return cell, plan


START = [0.0, -10.0, 10.0, 0.0, 40.0, 0.0]


def test_check_plan_routes_rows_without_vias_through_the_cells_start(started, monkeypatch):
    """A repeatability plan's rows without via-points go to the controller's trRepeatStart:
    the cell's [repeatability] start, not the default [0, 0, 0, 0, 30, 0]."""
    import calib.repeatroute as rr
    from calib.safeplan import check_plan

    cell, plan = started
    assert plan.via is None
    scene = scene_for_cell(cell)
    legs: list = []
    moves = rr.repeat_moves

    def spy(scene, q, ball, direction, via, *args, **kwargs):
        legs.append(via)
        return moves(scene, q, ball, direction, via, *args, **kwargs)

    monkeypatch.setattr(rr, "repeat_moves", spy)
    check_plan(scene, plan, 5.0, rr.cell_start_joints(cell, scene))
    check_plan(scene, plan, 5.0)  # no cell: the scene's own start pose
    np.testing.assert_allclose(np.concatenate(legs[0]), [START, START])
    np.testing.assert_allclose(np.concatenate(legs[1]), [rr.REPEAT_START_DEG] * 2)


def test_simulated_arrivals_start_from_the_cells_start(started):
    from calib.app.demo_repeat import simulate_arrivals

    cell, plan = started
    world = SimulatedCell(cell.model, cell, DeviceSpec.from_cell(cell), seed=0)
    stops: list[np.ndarray] = []
    move = world.on_motion

    def record(q):
        stops.append(np.asarray(q, dtype=float))
        move(q)

    world.on_motion = record  # type: ignore[method-assign]
    meas = simulate_arrivals(world, plan)
    assert meas.n == 2
    np.testing.assert_allclose(stops[0], START)
    assert sum(np.allclose(q, START) for q in stops) == 2  # each row comes from the start pose


#: Random cell 0's first ball-1 pose of calibration_plan(per_ball=6, seed=0): its first retract
#: point keeps 12 mm between link 4 and the device's tool changer.
CELL0_BALL1 = np.array([38.1534, 17.5712, 37.7688, -83.2211, 107.7004, 82.0381])


def test_the_first_guesses_margin_is_kept_only_against_the_cell_in_w(tmp_path):
    """The TCP guess and the ball frame's turn move only the cell placed in {W} relative to the
    robot: the robot's own bodies (link 4 against the tool changer on the flange), obstacles in
    frame "0" and the floor keep model_margin, not 3 mm more. From CELL0_BALL1 the bridge
    refused ("jog link 4 away from changer (12 mm)"); it now serves, and the served turns keep
    13 mm from the plate and the balls' stems."""
    sys_path_cellgen()
    from cellgen import write_random_cell

    from calib.cell import load_cell
    from calib.setupturns import far_scene, plan_setup_turns, turn_scene

    cell = load_cell(write_random_cell(0, tmp_path / "cell0.toml"))
    scene = scene_for_cell(cell)
    sc = turn_scene(scene, CELL0_BALL1)
    far, need = far_scene(sc, 3.0)
    assert need == sc.geometry.clearance + sc.geometry.model_margin
    w, f = sc.world, far.world
    frame = {o.name: o.frame for o in sc.geometry.obstacles}
    np.testing.assert_allclose(f.stem_r, w.stem_r + 2.0)
    for n, a, b in zip(w.box_names, w.box_half, f.box_half):
        np.testing.assert_allclose(b - a, 2.0 if n == "plate" or frame.get(n) == "W" else 0.0)
    for n, a, b in zip(w.cyl_names, w.cyl_r, f.cyl_r):
        assert b - a == (2.0 if frame[n] == "W" else 0.0)
    plan = plan_setup_turns(scene, CELL0_BALL1, 5.0)
    assert plan.check.clearance >= sc.geometry.clearance


def sys_path_cellgen() -> None:
    import sys

    here = str(Path(__file__).resolve().parent)
    if here not in sys.path:
        sys.path.insert(0, here)
