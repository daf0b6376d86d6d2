"""`trical plan` end to end against the cell's geometry: clear plans, --check on planted
collisions, the PlanCheck.mod dry run, the picture."""
import numpy as np
import pytest

from calib.cell import cell_to_toml, default_cell
from calib.cli import main
from calib.collision import scene_for_cell
from calib.model import base_pose, tcp
from calib.plan import Plan, read_plan, write_plan
from calib.safeplan import check_plan

OBSTACLE = '\n[[geometry.obstacle]]\nname = "{name}"\nframe = "W"\nsphere = {{ centre = [{x}, {y}, {z}], radius = {r} }}\n'


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    d = tmp_path_factory.mktemp("plan")
    cell = default_cell()
    (d / "cell.toml").write_text(cell_to_toml(cell), encoding="utf-8")
    assert main(["plan", str(d / "cell.toml"), "--per-ball", "2", "--seed", "4", "--reference-every", "0",
                 "-o", str(d / "plan.csv"),
                 "--rapid", str(d / "PlanCheck.mod"), "--picture", str(d / "cell.png")]) == 0
    return d, cell


def test_written_plan_keeps_the_clearance_and_has_via_points(made, capsys):
    d, cell = made
    plan = read_plan(d / "plan.csv")
    assert plan.via is not None and all(len(v) >= 1 for v in plan.via)
    assert (d / "plan.csv").read_text().startswith("config,ball,via,q1")
    assert main(["plan", "--check", str(d / "plan.csv"), str(d / "cell.toml")]) == 0
    out = capsys.readouterr().out
    assert "smallest clearance" in out and "required 10 mm" in out
    assert (d / "cell.png").stat().st_size > 10_000


def test_check_finds_a_configuration_through_an_obstacle(made, capsys):
    d, cell = made
    plan = read_plan(d / "plan.csv")
    x, y, z = tcp(cell.model, plan.q[2:3])[0] + np.array([0.0, 0.0, 60.0])
    bad = d / "obstacle.toml"
    bad.write_text(cell_to_toml(cell) + OBSTACLE.format(name="lamp", x=x, y=y, z=z, r=30.0), encoding="utf-8")
    capsys.readouterr()
    assert main(["plan", "--check", str(d / "plan.csv"), str(bad)]) == 1
    err = capsys.readouterr().err
    assert f"config {plan.config[2]}: probe pose clearance" in err and "lamp" in err


def test_check_finds_a_move_through_a_ball(made, capsys):
    d, cell = made
    plan = read_plan(d / "plan.csv")
    # A hand-made via-point into config k with the TCP 15 mm above ball 3 (probed by neither row
    # k-1 nor k): the retract point of a row on ball 3, a pose the arm itself can stand in.
    from calib.route import stops

    k = next(i for i in range(1, len(plan)) if 3 not in (plan.ball[i - 1], plan.ball[i]))
    j = int(np.flatnonzero(plan.ball == 3)[0])
    q_ball = stops(scene_for_cell(cell), plan.q[j:j + 1], plan.ball[j:j + 1]).retract[0]
    via = list(plan.via)
    via[k] = np.vstack([via[k][:1], q_ball, via[k][1:]])
    hand = d / "hand.csv"
    write_plan(Plan(plan.config, plan.ball, plan.q, kind=plan.kind, via=tuple(via)), hand)
    capsys.readouterr()
    assert main(["plan", "--check", str(hand), str(d / "cell.toml")]) == 1
    err = capsys.readouterr().err
    assert f"config {plan.config[k]}: transfer (MoveAbsJ) clearance" in err and "ball 3" in err


def test_check_refuses_more_via_points_than_the_controller_follows(made, capsys):
    """TriCal.mod stops at its trMaxVia-th via-point with the device next to a ball: a hand-made
    route with more is a violation of --check, named by its row."""
    from calib.motion import MAX_VIA

    d, cell = made
    assert MAX_VIA == 20  # TriCal.mod's PERS num trMaxVia:=20
    plan = read_plan(d / "plan.csv")
    via = list(plan.via)
    k = 1
    # the planned route into row k with its first via-point repeated: the same motion, more stops
    via[k] = np.vstack([via[k][:1]] * (MAX_VIA + 1 - len(via[k]) + 1) + [via[k][1:]])
    assert len(via[k]) == MAX_VIA + 1
    hand = d / "many_vias.csv"
    write_plan(Plan(plan.config, plan.ball, plan.q, kind=plan.kind, via=tuple(via)), hand)
    capsys.readouterr()
    assert main(["plan", "--check", str(hand), str(d / "cell.toml")]) == 1
    err = capsys.readouterr().err
    assert f"config {plan.config[k]}: {MAX_VIA + 1} via-points, more than TriCal.mod follows (trMaxVia 20)" in err
    assert "clearance" not in err  # the route itself stays clear


def test_old_plans_without_routes_fail_the_check(made):
    # The collision-naive plan (no via-points): direct joint moves between retract points.
    d, cell = made
    plan = read_plan(d / "plan.csv")
    naive = Plan(plan.config, plan.ball, plan.q, kind=plan.kind)
    check = check_plan(scene_for_cell(cell), naive, cell.probe["max_step"])
    assert any("transfer" in v for v in check.violations)


def test_plancheck_module_passes_rapid_check(made):
    d, cell = made
    text = (d / "PlanCheck.mod").read_text()
    plan = read_plan(d / "plan.csv")
    assert text.count("MoveAbsJ") == sum(len(v) for v in plan.via) + 2 * len(plan)
    assert text.count("MoveL RelTool") == len(plan)
    # The probe joints of each row are the plan's, written by the one jointtarget writer
    # (calib.rapid_data, 6 decimals: the plan's own digits).
    import re

    from calib.rapid_data import fmt_jointtarget
    probes = [m for m in re.findall(r"MoveAbsJ (\[\[.*?\]\]),pcProbeSpeed", text)]
    assert probes == [fmt_jointtarget(q) for q, b in zip(plan.q, plan.ball) if b > 0]
    got = np.array([[float(v) for v in p[2:p.index("]")].split(",")] for p in probes])
    assert np.abs(got - plan.q[plan.ball > 0]).max() < 1e-6
    from pathlib import Path
    data = Path(__file__).resolve().parents[2] / "rapid" / "modules" / "TriCalData.mod"
    assert main(["rapid", "check", str(d / "PlanCheck.mod"), str(data)]) == 0


def test_workspace_validation_plan_respects_floor_and_obstacles(tmp_path):
    cell = default_cell()
    c = tmp_path / "cell.toml"
    T0 = base_pose(cell.model)
    # An obstacle in front of the robot, in {0}.
    c.write_text(cell_to_toml(cell) + '\n[[geometry.obstacle]]\nname = "post"\nframe = "0"\n'
                 'cylinder = { base = [300.0, 0.0, 0.0], top = [300.0, 0.0, 900.0], radius = 60.0 }\n', encoding="utf-8")
    out = tmp_path / "val.csv"
    assert main(["plan", str(c), "--validation", "--workspace", "-n", "12", "--seed", "3", "-o", str(out)]) == 0
    v = read_plan(out)
    from calib.cell import load_cell
    cell = load_cell(c)
    scene = scene_for_cell(cell)
    check = check_plan(scene, v, cell.probe["max_step"])
    assert not check.violations
    z0 = (tcp(cell.model, v.q) - T0[:3, 3]) @ T0[:3, 2]
    assert z0.min() > cell.geometry.floor_z
