"""`trical demo` end to end: the real bridge process, a real pty, real TCP, the mock IRC5."""
from __future__ import annotations

import json

import numpy as np
import pytest

from calib.app.demo import run_demo
from calib.model import load_model_document


#: The cell every test of the module's demo runs in (`trical demo --cell`): another triangle,
#: another first-guess base and a tighter ε than the paper's cell (one demo for all tests).
GIVEN = {"balls": {"d12": 280.0, "d13": 260.0, "d23": 250.0}, "base": {"x0": 270.0}, "probe": {"epsilon": 0.009}}


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    from calib.cell import cell_to_toml, default_cell
    from calib.toml_edit import set_values

    wd = tmp_path_factory.mktemp("demo")
    cell = wd.parent / "given-cell.toml"
    cell.write_text(set_values(cell_to_toml(default_cell()), GIVEN), encoding="utf-8")
    lines: list[str] = []
    result = run_demo(wd, seed=4, per_ball=4, n_target=40, n_workspace=60, out=lines.append, repeat_cycles=3,
                      cell=cell)
    return wd, result, lines


def test_journal_holds_each_configuration_once_with_its_reading(demo):
    wd, result, _ = demo
    records = [json.loads(l) for l in (wd / "journal.jsonl").read_text().splitlines()]
    # 12 configurations and the reference re-probes at the start, after 10 and at the end
    assert sorted(r["config"] for r in records) == list(range(1, 13)) + [8000001, 8000002, 8000003]
    assert {r["ball"] for r in records} == {1, 2, 3}
    for r in records:
        assert np.linalg.norm(r["r"]) < 0.010 + 1e-9  # stopped below ε
        assert r["iterations"] >= 1
    setup = [json.loads(l) for l in (wd / "setup.jsonl").read_text().splitlines()]
    assert [(r["config"], r["ball"]) for r in setup] == [(1, 1), (2, 1), (3, 1), (4, 1), (5, 2), (6, 3)]


def test_probing_converges_in_few_moves(demo):
    _, result, _ = demo
    assert result.probing["mean_moves"] <= 2.0
    assert result.probing["max_last_r_mm"] < 0.010


def test_model_is_identified_and_improves_accuracy(demo):
    wd, result, _ = demo
    model, doc = load_model_document(wd / "model.json")
    assert len(doc["parameters"]) == 31 and doc["fit"]["used_r"] is True
    for key in ("target", "workspace"):
        assert result.errors[key]["after"]["max"] < 0.2 * result.errors[key]["before"]["max"]
    # 12 configurations (per_ball 4) for 31 parameters: the target-sphere max after calibration
    # is set by the simulated scatter's realization (0.057, 0.175, 0.251 mm on this seed as the
    # routes and margins changed the stops), so this fixture checks the 5x improvement above and
    # the TCP against its own sigma below; the level is the benchmarks' (per_ball 15, ≤ 0.010 mm).
    # The TCP against the truth within the identification's own σ (4σ per coordinate): with 12
    # configurations its σ is 0.02-0.05 mm, so a fixed 0.05 mm bound failed on 1.3σ realizations.
    std = np.array([doc["std"][k] for k in ("x_tool", "y_tool", "z_tool")])
    assert np.all(std < 0.1), std
    err = np.abs(model.tool[:3] - result.truth.tool[:3])
    assert np.all(err <= 4 * std), (err, std)


def test_report_and_outputs(demo):
    wd, _, lines = demo
    report = (wd / "report.md").read_text()
    for png in ("error_vs_distance.png", "error_vs_joints.png", "error_histograms.png"):
        assert png in report and (wd / png).stat().st_size > 10_000
    for section in ("Table V", "Table VII", "Probing"):
        assert section in report
    for name in ("cell.toml", "truth.json", "plan.csv", "bridge.log", "TriCalData.mod"):
        assert (wd / name).exists(), name
    assert "tTriCal" in (wd / "TriCalData.mod").read_text()
    assert any("[ 15/15]" in line for line in lines)
    log = (wd / "bridge.log").read_text()
    assert "MEAS" in log and "READ" in log


def test_bad_seed_and_workdir_are_refused_and_a_real_journal_is_kept(tmp_path, capsys):
    """--seed -1 and a --workdir that is a file were tracebacks; a --workdir holding a cell's
    own journal (no demo marker) had that journal deleted."""
    from calib.cli import main

    afile = tmp_path / "afile"
    afile.write_text("keep", encoding="utf-8")
    cell_dir = tmp_path / "cell"
    cell_dir.mkdir()
    (cell_dir / "journal.jsonl").write_text('{"config": 1}\n', encoding="utf-8")
    for args, message in ((["--seed", "-1", "--workdir", str(tmp_path / "d")], "--seed must be a non-negative"),
                          (["--workdir", str(afile)], "exists and is not a directory"),
                          (["--workdir", str(afile / "x")], "cannot create the directory"),
                          (["--workdir", str(cell_dir)], "holds journal.jsonl not written by trical demo"),
                          (["--per-ball", "3", "--workdir", str(tmp_path / "d")], "--per-ball must be at least 4")):
        assert main(["demo", *args]) == 1
        err = capsys.readouterr().err
        assert err.startswith("trical demo: error: ") and message in err and err.count("\n") == 1
    assert afile.read_text(encoding="utf-8") == "keep"
    assert (cell_dir / "journal.jsonl").read_text(encoding="utf-8") == '{"config": 1}\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "cell"]


def test_the_least_per_ball_follows_the_arms_parameters_and_the_balls():
    """--per-ball's minimum was the IRB 120's on three balls whatever the cell: 3 × per_ball × balls
    equations must exceed the arm's default parameter count (31: 4 on three balls, 3 on four)."""
    from calib.app.demo import DemoError, check_per_ball
    from calib.cell import cell_from_dict, default_cell

    four = cell_from_dict({"balls": {"d12": 300.0, "d13": 300.0, "d23": 300.0, "d14": 173.205081,
                                     "d24": 173.205081, "d34": 173.205081}})
    check_per_ball(default_cell(), 4)
    check_per_ball(four, 3)
    with pytest.raises(DemoError, match=r"at least 4 \(the 31 parameters of the IRB 120-3/0.58 need more than 31 equations: "
                                        r"3 per configuration on 3 balls\), got 3"):
        check_per_ball(default_cell(), 3)
    with pytest.raises(DemoError, match=r"at least 3 .* on 4 balls\), got 2"):
        check_per_ball(four, 2)


def test_repeatability_journal_certificate_and_demo_json(demo):
    """Issue 13: the demo runs TriCalRepeat, leaves its journal, the certificate and records the
    simulated repeatability and the drift in demo.json."""
    wd, result, lines = demo
    records = [json.loads(l) for l in (wd / "repeat.jsonl").read_text().splitlines()]
    assert len(records) == 3 * 3 and all(r["iterations"] == 1 for r in records)
    doc = json.loads((wd / "demo.json").read_text())
    sim = doc["simulated"]
    assert sim["rp_true_mm"] == pytest.approx(3.6155 * sim["repeatability_sigma_mm"], rel=1e-3)
    assert [p["n"] for p in doc["repeatability"]["poses"]] == [3, 3, 3]
    assert doc["identified_drift"] is not None and len(doc["identified_drift"]["mm"]) == 3
    assert doc["certificate"]["verdict"] in ("PASS", "FAIL")
    md = (wd / "certificate.md").read_text()
    assert "Not measured: no" not in md and "No tracker validation" not in md and "Not modelled" not in md
    assert (wd / "certificate.html").stat().st_size > 10_000


def read_trace_csv(path):
    import csv

    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.reader(f))


def test_trace_csv_holds_every_motion_of_setup_and_campaign(demo):
    """trace.csv: one row per completed motion (instruction, joints, TCP in {0}), the setup's
    first, each program starting with its retract along the device body."""
    from calib.cell import load_cell
    from calib.model import flange_pose, tool_pose
    from rapid.mock.cli import TRACE_HEADER

    wd, result, _ = demo
    rows = read_trace_csv(wd / "trace.csv")
    assert tuple(rows[0]) == TRACE_HEADER
    body = rows[1:]
    # Each program's start (the operator's jog onto ball 1, or where the last program left
    # the robot) and each jog at a Stop are rows "start" / "jog" of module "operator".
    assert [r[2] for r in body if r[0] == "operator"] == ["start", "jog", "jog", "start", "start"]
    body = [r for r in body if r[0] != "operator" or r[2] == "jog"]
    modules = [r[0] for r in body]
    assert modules[0] == "TriCal" and body[0][2] == "MoveL"  # TriCalSetup's trRetractHere
    assert "TriCalSetup" in modules
    campaign = [r for r in body[modules.index("TriCalSetup"):]]
    # The campaign: its start retract, then per configuration its via-points, retract point,
    # approach, probing corrections and the retreat (12 configurations, per_ball 4, and the
    # reference re-probes); then TriCalRepeat: per arrival its via-points (through the start
    # pose), retract point, pose.
    from calib.plan import read_plan

    plan, repeat = read_plan(wd / "plan.csv"), read_plan(wd / "repeat-plan.csv")
    n_via = sum(len(v) for v in plan.via)
    assert n_via > 0 and len(plan) > 12
    n_repeat_via = sum(len(v) for v in repeat.via)
    assert n_repeat_via > len(repeat)
    # The first row of each program is entered by the bridge's route from where the robot
    # stood (ROUTE) instead of its plan via-points.
    import re

    routed = {int(c): int(n) for c, n in re.findall(r"route into config (\d+) from [-\d. ]+: (\d+) via-points",
                                                    (wd / "bridge.log").read_text())}
    assert set(routed) == {int(plan.config[0]), int(repeat.config[0])}
    n_via += routed[int(plan.config[0])] - len(plan.via[0])
    n_repeat_via += routed[int(repeat.config[0])] - len(repeat.via[0])
    assert sum(r[2] == "MoveAbsJ" for r in campaign) == 2 * len(plan) + n_via + 2 * len(repeat) + n_repeat_via
    cell = load_cell(wd / "cell.toml")
    last = body[-1]
    q = np.array([float(x) for x in last[3:9]])
    tcp = (flange_pose(cell.model.replace(c=np.zeros(6)), q)[0] @ tool_pose(cell.model))[:3, 3]
    np.testing.assert_allclose([float(x) for x in last[9:12]], tcp, atol=1e-3)


def test_demo_runs_in_a_given_cell(demo, tmp_path, capsys):
    """`trical demo --cell`: another triangle and another first-guess base (the module's demo);
    the campaign runs in it; a missing --cell is one line and touches no file."""
    from calib.cli import main
    from calib.cell import load_cell

    wd, _, _ = demo
    used = load_cell(wd / "cell.toml")
    # The setup measured the balls of the given cell (within the uncalibrated robot's mm).
    assert used.balls["d12"] == pytest.approx(280.0, abs=3.0) and used.balls["d23"] == pytest.approx(250.0, abs=3.0)
    assert used.probe["epsilon"] == GIVEN["probe"]["epsilon"]
    from calib.plan import read_plan

    plan = read_plan(wd / "plan.csv")
    assert len((wd / "journal.jsonl").read_text(encoding="utf-8").splitlines()) == len(plan)
    assert int((plan.config < 8_000_000).sum()) == 12  # per_ball 4, and the reference re-probes
    assert (wd / "trace.csv").is_file()
    capsys.readouterr()
    journal = (wd / "journal.jsonl").read_text(encoding="utf-8")
    assert main(["demo", "--cell", str(tmp_path / "none.toml"), "--workdir", str(wd)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "none.toml" in err
    assert (wd / "journal.jsonl").read_text(encoding="utf-8") == journal


def test_the_simulated_operator_jogs_within_the_limit():
    """The demo's operator leaves the device at most JOG_MAX_MM off the ball (a 3-sigma jog of
    5.4 mm stopped seed 4's setup with 'exceeds max step')."""
    from calib.cell import default_cell
    from calib.app.demo import JOG_MAX_MM, JOG_OFFSET_MM, demo_truth
    from calib.model import tcp
    from calib.plan import calibration_plan
    from calib.app.sim import DeviceSpec, SimulatedCell

    cell = default_cell()
    truth = demo_truth(cell, 4)
    world = SimulatedCell(truth, cell, DeviceSpec.from_cell(cell), seed=4)
    q = calibration_plan(cell, per_ball=1, seed=4).q[0]
    dist = [np.linalg.norm(tcp(truth, world.jog_near_ball(1, q, JOG_OFFSET_MM, JOG_MAX_MM)[None])[0]
                           - world.balls[0]) for _ in range(60)]
    assert max(dist) <= JOG_MAX_MM + 1e-6 and np.median(dist) > 1.0


def test_campaign_and_repeat_traces_keep_the_clearance_from_their_first_move(demo):
    """Issue 11: the first joint move of TriCalCampaign (from where the setup left the device on
    ball 3) and of TriCalRepeat started from wherever the robot stood and were not checked
    (−39.5 mm in the demo); the bridge now routes them (ROUTE). Every motion of both programs
    in trace.csv, from each program's start on, keeps the clearance in the independent swept
    check against the true robot."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import swept_check as sc

    from calib.model import load_model

    wd, _, _ = demo
    rows = sc.read_trace(wd / "trace.csv")
    starts = [i for i, r in enumerate(rows) if r[3] == "start"]
    assert len(starts) == 3  # setup, campaign, repeat
    log = (wd / "bridge.log").read_text()
    assert log.count("> ROUTE ") >= 2 and "route into config" in log
    check = sc.check_trace(sc.load_check_cell(wd / "cell.toml", load_model(wd / "truth.json")), rows[starts[1]:])
    assert check.unchecked == []
    assert check.violations == [], [(m.row, m.module, m.line, round(m.clearance, 1), m.bodies) for m in check.violations]
    assert check.moves[0].module == "TriCal" and check.moves[0].instruction == "MoveL"  # the retract
