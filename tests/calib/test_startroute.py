"""Issue 11: the first move after a (re)start is routed by the bridge from where the robot stands
(`ROUTE`, calib.startroute, `trical bridge --cell`). Restarted with the device on ball k, the
plan's own via-points of config k (planned from config k−1's retract point) would drive the
device through the cell; the routed run keeps the clearance in the independent swept check."""
from __future__ import annotations

import socket
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from bridge.errors import NoRouteError
from bridge.journal import Journal, make_measurement
from bridge.plan import plan_fingerprint, read_plan as read_bridge_plan
from bridge.server import BridgeServer, Campaign
from calib.cell import cell_to_toml, default_cell
from calib.collision import scene_for_cell
from calib.motion import check_moves, reach_bounds
from calib.route import stops, transfer_moves
from calib.startroute import StartRouter, start_index

sys.path.insert(0, str(Path(__file__).resolve().parent))
import swept_check as sc  # noqa: E402

DATA = Path(__file__).resolve().parent / "data"
#: A 15-row plan of the paper's cell (trical plan --per-ball 4 --seed 3, with its via-points).
PLAN = DATA / "route-plan.csv"
#: The row the E-stop came at: config 5 on ball 2, after configs 8000001, 1 .. 4 on ball 1.
ROW = 5
MODULES = Path(__file__).resolve().parents[2] / "rapid" / "modules"


@pytest.fixture(scope="module")
def cell():
    return default_cell()


@pytest.fixture(scope="module")
def scene(cell):
    return scene_for_cell(cell)


@pytest.fixture(scope="module")
def router(cell):
    return StartRouter.for_cell(cell)


@pytest.fixture(scope="module")
def rows():
    return read_bridge_plan(PLAN)


def _legs_clearance(scene, points, corridors) -> float:
    rho = reach_bounds(scene)
    return min(m.clearance for m in check_moves(scene, transfer_moves(scene, 0, points, corridors, 5 + 1e-6, rho)))


def test_route_from_a_ball_is_clear_where_the_plans_via_points_are_not(scene, router, rows):
    """From config k's retract point (a restart on ball k) into config k: the plan's via-points
    (via config k−1's lift point) hit the cell; the route lifts first and keeps the clearance."""
    q = np.array([r.q_deg for r in rows])
    ball = np.array([r.ball for r in rows])
    st = stops(scene, q, ball)
    k = ROW
    here = st.retract[k]
    plan_via = np.array(rows[k].via)
    assert _legs_clearance(scene, [here, *plan_via, st.retract[k]], [st.corridor[k]]) < scene.geometry.clearance
    route = np.array(router(rows[k], tuple(here)))
    assert len(route) >= 2 and not np.allclose(route[-1], plan_via[0])
    assert _legs_clearance(scene, [here, *route, st.retract[k]], [st.corridor[k]]) >= scene.geometry.clearance
    np.testing.assert_allclose(route[-2:], np.array(st.down(k)), atol=1e-6)  # ends down the row's lift point and knee


def test_a_repeat_row_is_routed_to_the_start_pose_and_keeps_its_own_via_points(router, rows, scene):
    """TriCalRepeat's first row after a restart (here: retracted from ball 1): the route leads
    to the start pose and continues with the row's via-points from there."""
    from calib.repeatroute import REPEAT_START_DEG

    row = rows[ROW]
    fwd = [(10.0, -20.0, 30.0, 0.0, 60.0, 0.0)]
    rep = row.__class__(row.config, row.ball, row.q_deg, via=(rows[2].via[0], tuple(REPEAT_START_DEG), *fwd))
    assert start_index(np.array(rep.via)) == 1
    here = stops(scene, np.array([rows[ROW - 1].q_deg]), np.array([1])).retract[0]
    route = np.array(router(rep, tuple(here)))
    at = start_index(route)
    assert at is not None and at >= 1  # lifted off the ball first
    np.testing.assert_allclose(route[at:], [REPEAT_START_DEG, *fwd])


def test_no_route_names_what_blocks_it(cell, rows):
    """A cell with a block over the balls: no candidate is clear; the reason fits one ERR line."""
    import dataclasses

    from calib.geometry import Obstacle

    blocked = scene_for_cell(cell)
    geo = blocked.geometry
    roof = Obstacle("roof", "W", "box", {"centre": np.array([150.0, 90.0, 60.0]), "size": np.array([900.0, 900.0, 20.0])})
    blocked = scene_for_cell(dataclasses.replace(cell, geometry=dataclasses.replace(geo, obstacles=geo.obstacles + (roof,))))
    q = np.array(rows[ROW].q_deg)
    st = stops(blocked, q[None], np.array([rows[ROW].ball]))
    with pytest.raises(NoRouteError) as exc:
        StartRouter(blocked, 5.0)(rows[ROW], tuple(st.retract[0]))
    assert str(exc.value).startswith("no clear route from here (direct ") and "roof" in str(exc.value)
    assert len(str(exc.value)) <= 67


class ZeroReader:
    """Indicators that read zero: the robot stands on the ball centre at the planned joints."""

    class Sample:
        r_mm = (0.0, 0.0, 0.0)

        def age_ms(self, now=None) -> float:
            return 1.0

    def __call__(self):
        return self.Sample()


def test_restart_on_ball_k_routes_clear_on_the_mock(tmp_path, cell, router, rows):
    """TriCalCampaign restarted after an E-stop on ball k (config 5, trRetracted FALSE), the
    journal holding the configs before it, the bridge with the cell's route planner: the
    controller retracts, asks ROUTE from there and follows it; every motion of the run keeps
    the clearance in the independent swept check."""
    from calib.app.controller_model import ControllerKinematics
    from rapid.mock import Controller, Interpreter
    from rapid.mock.controller import Output
    from rapid.parser import parse_file

    served = rows[:ROW + 2]
    journal = Journal(tmp_path / "journal.jsonl")
    fp = plan_fingerprint(served)
    for r in served[:ROW]:
        journal.append(make_measurement(r.config, r.ball, r.q_deg, (0.0, 0.0, 0.0), 1, plan=fp))
    calls = []

    def logged(planned, here):
        calls.append((planned.config, here))
        return router(planned, here)

    server = BridgeServer(("127.0.0.1", 0), Campaign(served, journal), ZeroReader(), router=logged)
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
    thread.start()
    q_start = np.array(rows[ROW].q_deg)
    ctl = Controller(ControllerKinematics(cell.model.replace(c=np.zeros(6))), q_start_deg=q_start, output=Output())
    interp = Interpreter(ctl, max_steps=2_000_000)
    interp.load_modules([parse_file(MODULES / "TriCal.mod"), parse_file(MODULES / "TriCalData.mod")])
    interp.set_value("trBridgePort", float(server.address[1]))
    interp.set_value("trRetracted", False)
    try:
        result = interp.run("TriCalCampaign")
    finally:
        server.stop()
        thread.join(5)
        journal.close()
    assert result.status == "ok", ctl.output.lines
    assert "TriCal: campaign complete, 2 configurations measured" in ctl.output.lines
    assert [c for c, _ in calls] == [rows[ROW].config]
    np.testing.assert_allclose(calls[0][1], ctl.trace[0].q, atol=1e-3)  # ROUTE from after the retract
    cell_file = tmp_path / "cell.toml"
    cell_file.write_text(cell_to_toml(cell), encoding="utf-8")
    check_cell = sc.load_check_cell(cell_file)
    trace = [(1, "operator", 0, "start", q_start)] + [
        (k, t.module, t.line, t.instruction, np.array(t.q)) for k, t in enumerate(ctl.trace, 2)]
    check = sc.check_trace(check_cell, trace)
    assert check.unchecked == []
    assert check.violations == [], [(m.row, m.line, round(m.clearance, 1), m.bodies) for m in check.violations]
    # Without ROUTE (an older bridge) the same start would have followed the plan's via-points.
    first = [t for t in trace[:2]] + [(0, "TriCal", 0, "MoveAbsJ", np.array(v)) for v in rows[ROW].via]
    old = sc.check_trace(check_cell, first)
    assert old.violations, [round(m.clearance, 1) for m in old.moves]


def test_trical_bridge_with_cell_answers_route_over_tcp(tmp_path, cell, rows, scene):
    """`trical bridge --cell`: the calib wrapper builds the route planner from the cell file and
    passes it to the bridge; over a real socket a ROUTE from a ball is answered with the
    via-points of a clear route."""
    (tmp_path / "cell.toml").write_text(cell_to_toml(cell), encoding="utf-8")
    cmd = [sys.executable, "-m", "calib.cli", "bridge", "--serial", "loop://", "--listen", "127.0.0.1:0",
           "--plan", str(PLAN), "--journal", str(tmp_path / "j.jsonl"), "--cell", str(tmp_path / "cell.toml")]
    err = open(tmp_path / "bridge.err", "wb")
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=err, text=True)
    try:
        line = proc.stdout.readline()
        assert line.startswith("listening on "), (tmp_path / "bridge.err").read_text()
        port = int(line.rsplit(":", 1)[1])
        st = stops(scene, np.array([rows[ROW].q_deg]), np.array([rows[ROW].ball]))
        here = st.retract[0]
        with socket.create_connection(("127.0.0.1", port), timeout=20) as s:
            f = s.makefile("rwb")

            def ask(text: str) -> str:
                f.write(text.encode() + b"\n")
                f.flush()
                reply = f.readline()
                assert reply.endswith(b"\n") and len(reply) <= 80
                return reply[:-1].decode()

            assert ask("HELLO IRC5 1").startswith("OK HELLO")
            reply = ask(f"ROUTE {rows[ROW].config} " + " ".join(f"{v:.4f}" for v in here))
            assert reply.startswith(f"OK ROUTE {rows[ROW].config} "), reply
            n = int(reply.split()[3])
            via = [[float(x) for x in ask(f"ROUTE {rows[ROW].config} {k}").split()[4:]] for k in range(1, n + 1)]
            assert ask(f"ROUTE {rows[ROW].config} {n + 1}") == f"OK ROUTE {rows[ROW].config} {n + 1} END"
            assert ask("BYE") == "OK BYE"
        assert _legs_clearance(scene, [here, *np.array(via), st.retract[0]], [st.corridor[0]]) >= scene.geometry.clearance
    finally:
        proc.terminate()
        proc.wait(10)
        err.close()


def test_the_router_routes_to_the_cells_start_pose(cell, tmp_path):
    """Issue 11: `trical bridge --cell` routes repeatability rows to the cell's start pose —
    `[repeatability] start` when given, the automatic one where the default is blocked — the
    pose `trical plan --repeatability` planned through."""
    from calib.cell import load_cell
    from calib.model import fk
    from calib.repeatroute import REPEAT_START_DEG, cell_start_pose

    np.testing.assert_allclose(StartRouter.for_cell(cell).repeat_start, REPEAT_START_DEG)
    given = [0.0, -10.0, 10.0, 0.0, 40.0, 0.0]
    p = tmp_path / "given.toml"
    p.write_text(cell_to_toml(cell) + f"\n[repeatability]\nstart = {given}\n", encoding="utf-8")
    np.testing.assert_allclose(StartRouter.for_cell(load_cell(p)).repeat_start, given)
    x, y, z = fk(cell.model, REPEAT_START_DEG[None])[0, :3, 3]
    p = tmp_path / "blocked.toml"
    p.write_text(cell_to_toml(cell) + f'\n[[geometry.obstacle]]\nname = "at start"\nframe = "W"\n'
                 f"sphere = {{ centre = [{x:.3f}, {y:.3f}, {z:.3f}], radius = 30.0 }}\n", encoding="utf-8")
    blocked = load_cell(p)
    auto = cell_start_pose(blocked)
    assert auto.how == "automatic"
    np.testing.assert_allclose(StartRouter.for_cell(blocked).repeat_start, auto.q)


def test_a_route_blocked_straight_and_raised_goes_round_by_axis_1(tmp_path):
    """Issue 11, random cell 13: the campaign ended retracted from its last ball with the arm
    turned to −153.5°; every straight and raised candidate to the repeatability start pose runs
    link 3's motor into box 4 (direct −21.7 mm). A clear route exists: lifted, the arm takes
    the start pose's shape at the same axis-1 angle, then turns. Every leg is swept-checked."""
    from bridge.plan import Configuration
    from calib.cell import load_cell
    from calib.repeatroute import DIRECTIONS_TOOL
    from calib.startroute import start_corridors
    from cellgen import write_random_cell

    cell = load_cell(write_random_cell(13, tmp_path / "cell13.toml"))
    router = StartRouter.for_cell(cell)
    here = np.array([-153.5068, -105.8765, -9.8057, -120.4883, -96.3376, -166.4149])
    start, fwd = router.repeat_start, (-18.425844, 4.160613, 11.437050, -75.081594, -60.399905, 58.312112)
    row = Configuration(10001, 1, (-24.966558, -11.281581, 45.318887, -70.735625, -71.604132, 40.976335),
                        via=(tuple(start), fwd))
    scene, cors = router.scene, start_corridors(router.scene, here, DIRECTIONS_TOOL)
    route = np.array(router(row, tuple(here)))
    at = start_index(route, start)
    assert at is not None and at >= 2
    np.testing.assert_allclose(route[at:], [start, fwd])
    assert _legs_clearance(scene, [here, *route[:at + 1]], cors) >= scene.geometry.clearance


def test_a_restart_off_a_tilted_approach_goes_up_the_body_to_the_knee_then_straight_up(tmp_path):
    """Demo seed 8 stopped TriCalRepeat with ERR NOROUTE: the campaign ended on a ball-1 row whose
    tilted body the planner admits since the way up turns straight up at the knee; from 30 mm up
    that body (the last retract, then trRetractHere) neither the lift up the body to the safe
    height nor straight up is clear (the tips against ball 1), and the start route knew no other
    way up. Now it goes up the body to the knee and straight up, as the planner's routes do."""
    from bridge.plan import Configuration
    from calib.cell import load_cell
    from calib.model import fk
    from calib.route import body_world, knee_distance
    from calib.startroute import lift_heads

    text = cell_to_toml(default_cell())
    for key, value in (("x0", 153.2131), ("y0", -257.7427), ("z0", -227.3672), ("alpha0", 90.3132),
                       ("beta0", -1.1282), ("phi0", -0.3139), ("x_tool", 149.7601), ("y_tool", 3.0064),
                       ("z_tool", 120.3863)):
        lines = [f"{key} = {value}" if line.split(" = ")[0] == key else line for line in text.splitlines()]
        text = "\n".join(lines) + "\n"
    (tmp_path / "cell.toml").write_text(text, encoding="utf-8")
    cell = load_cell(tmp_path / "cell.toml")
    router = StartRouter.for_cell(cell)
    scene = router.scene
    here = np.array([-10.9493, -2.7468, 55.0167, -90.5642, -97.1082, 26.5247])
    row = Configuration(10001, 1, (62.0297, 51.3059, 4.7941, -83.1703, 101.3725, 71.8384),
                        via=((0.0, 0.0, 0.0, 0.0, 30.0, 0.0), (59.0194, 40.8504, 0.6238, -88.3117, 100.4700, 56.8365),
                             (59.1956, 49.0891, 1.8034, -86.4667, 100.1622, 66.4057)))
    route = np.array(router(row, tuple(here)))
    T = fk(scene.model, np.vstack([here, route[:2]]))
    w = body_world(scene, T[:1])[0]
    up_body = T[1, :3, 3] - T[0, :3, 3]
    np.testing.assert_allclose(up_body / np.linalg.norm(up_body), w, atol=1e-6)  # up the body ...
    ball = scene.world.sphere_c[0]
    assert float((T[1, :3, 3] - ball) @ w) == pytest.approx(knee_distance(scene), abs=1e-6)  # ... to the knee
    np.testing.assert_allclose(T[2, :2, 3], T[1, :2, 3], atol=1e-6)  # then straight up
    assert T[2, 2, 3] == pytest.approx(scene.geometry.safe_height, abs=1e-6)
    assert start_index(route) is not None
    heads = lift_heads(scene, here)
    assert [len(h) for h in heads] == [1, 2, 1, 0]  # up the body, to the knee and up, straight up, none
    np.testing.assert_allclose(route[:2], heads[1], atol=1e-9)
    from calib.repeatroute import DIRECTIONS_TOOL
    from calib.startroute import start_corridors

    cors = start_corridors(scene, here, DIRECTIONS_TOOL)
    for head in (heads[0], heads[2]):  # the start route's only ways up before: both blocked at once
        first = check_moves(scene, transfer_moves(scene, 0, [here, head[0]], cors, 5 + 1e-6, router.rho))[0]
        assert first.clearance < scene.geometry.clearance and first.bodies == ("tips", "ball 1")
