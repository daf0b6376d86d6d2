"""`trical demo`: the whole paper on a simulated cell, through our real RAPID, bridge and mock.

The run, as a user would do it on a real cell (docs/real-cell.md), with the hardware
replaced: a true robot and the TriCal device (`calib.app.sim`) behind a U-WAVE-R emulator on a
pseudo-terminal, the bridge as a separate `trical bridge` process on a loopback port, and
the mock IRC5 running `TriCal.mod`, `TriCalSetup.mod` and `TriCalData.mod` as they ship.

Steps: the operator's jog onto ball 1 (a few mm off), the preliminary steps (four
orientations on ball 1, balls 2 and 3), `trical setup`, the plan, the campaign, then
identification (with and without the final readings r) and validation on 100
configurations in the target sphere and 500 in the whole workspace, and the report; one
function per stage (`prepare_workdir`, `demo_cell`, `run_setup_stage` in calib.app.demo_setup, `run_campaign_stage`,
`evaluate_stage`). `--cell CELL.toml` runs in that cell instead of the paper's; the mock's
motion trace of the setup and the campaign is left in trace.csv.
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from bridge.journal import read_journal
from calib.cell import Cell, cell_to_toml, default_cell, load_cell
from calib.app.controller_model import ControllerKinematics
from calib.drift import is_reference
from calib.errors import CalibError
from calib.identify import IdentificationResult, identify, write_model
from calib.measurements import load_measurements
from calib.paramset import default_candidates
from calib.model import COMPLIANCE_PARAMETERS, ANGLE_PARAMETERS, RobotModel, save_model, tcp
from calib.plan import write_plan
from calib.safeplan import plan_select, safe_calibration_plan
from calib.app.sim import DEVICE_SIGNS, DeviceSpec, SimulatedCell
from calib.app.simulate import error_stats, table_v_compliances, validation_sets

#: How far (mm, rms) the simulated operator leaves the TCP from the ball when jogging by eye,
#: and at most: an operator sees when the stems are not all on the ball, and TriCalSetup
#: refuses a first correction beyond trMaxStep (5 mm) anyway ("jog closer").
JOG_OFFSET_MM = 3.0
JOG_MAX_MM = 4.0


class DemoError(CalibError):
    """A step of the demo failed; the message says which and why."""


def modules_dir() -> Path:
    """Where the shipped RAPID modules are (package data of `rapid`)."""
    from importlib.resources import files

    return Path(str(files("rapid").joinpath("modules")))


def demo_truth(cell: Cell, seed: int) -> RobotModel:
    """The simulated robot: the cell's nominal with realistic errors (seeded) on the arm's own
    parameter set (calib.paramset.default_candidates: the paper's 31 on the IRB 120, with
    Hayati's β2 and c1 on the other catalogue arms).

    Link errors of the size Table V shows (σ 0.1 mm, 0.05°), a first-guess base and TCP off
    by about a millimetre (σ 1 mm, 0.3°: the setup measures them), compliances of Table V's
    magnitude (calib.app.simulate.table_v_compliances, ×U(0.5, 1.5)) with the device as payload."""
    rng = np.random.default_rng([seed, 0x7121CA1])
    nominal = cell.model
    compliances = table_v_compliances(nominal)
    values = {}
    for name in default_candidates(nominal):
        if name in COMPLIANCE_PARAMETERS:
            scale = rng.uniform(0.5, 1.5)
            if name in compliances:  # else no effect (no gravity torque on the axis): nominal
                values[name] = compliances[name] * scale
        elif name in ("x0", "y0", "z0", "x_tool", "y_tool", "z_tool"):
            values[name] = nominal.get(name) + rng.normal(0.0, 1.0)
        elif name in ("alpha0", "beta0", "phi0"):
            values[name] = nominal.get(name) + rng.normal(0.0, 0.3)
        elif name in ANGLE_PARAMETERS:
            values[name] = nominal.get(name) + rng.normal(0.0, 0.05)
        else:
            values[name] = nominal.get(name) + rng.normal(0.0, 0.1)
    return nominal.with_parameters(values).replace(name="truth")


class BridgeProcess:
    """`trical bridge` as a child process on a loopback port (the command a user runs)."""

    def __init__(self, serial_url: str, plan: Path, journal: Path, log: Path, cell: Path | None = None):
        cmd = [sys.executable, "-m", "calib.cli", "bridge", "--serial", serial_url,
               "--listen", "127.0.0.1:0", "--plan", str(plan), "--journal", str(journal),
               "--signs", ",".join("+" if s > 0 else "-" for s in DEVICE_SIGNS)]
        if cell is not None:  # the planners of ROUTE (first move) and TURN (setup turns)
            cmd += ["--cell", str(cell)]
        self.log = open(log, "a", encoding="utf-8")
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=self.log, text=True)
        try:
            self.port = self._wait_port()
        except BaseException:  # an interrupt while waiting must not leave the bridge running
            self.stop()
            raise

    def _wait_port(self, timeout_s: float = 300.0) -> int:
        # Generous: a crash is seen at once (poll); on a loaded PC the start takes a minute.
        found: list[int] = []

        def reader() -> None:
            for line in self.proc.stdout:  # type: ignore[union-attr]
                m = re.search(r"listening on [^:\s]+:(\d+)", line)
                if m and not found:
                    found.append(int(m.group(1)))
                self.log.write(line)
                self.log.flush()

        threading.Thread(target=reader, daemon=True).start()
        deadline = time.monotonic() + timeout_s
        while not found:
            if self.proc.poll() is not None:
                raise DemoError(f"the bridge exited with status {self.proc.returncode} (see {self.log.name})")
            if time.monotonic() > deadline:
                raise DemoError(f"the bridge did not start listening within {timeout_s:g} s")
            time.sleep(0.01)
        return found[0]

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()


@dataclass
class DemoResult:
    workdir: Path
    truth: RobotModel
    cell: Cell
    setup_tcp_error_mm: float
    identified: IdentificationResult
    identified_without_r: IdentificationResult
    errors: dict
    probing: dict
    timing: dict
    robot_time_s: float


def _run_rapid(cell: Cell, world: SimulatedCell, port: int, modules: list[Path], entry: str,
               q_start: np.ndarray, emit: Callable[[str], None], operator=None,
               trace: list | None = None, persistent: dict | None = None):
    """Load the modules on a fresh mock IRC5 (nominal controller model), run `entry`; the
    motions it completed are appended to `trace` (also when it stops). `persistent`: PERS
    data the controller keeps from one program to the next (name → value), set before the
    run and updated after it."""
    from rapid.mock import Controller, Interpreter
    from rapid.mock.controller import Output
    from rapid.parser import parse_file

    kin = ControllerKinematics(cell.model.replace(c=np.zeros(6)))
    ctl = Controller(kin, q_start_deg=q_start, on_motion=world.on_motion, output=Output(emit))
    world.on_motion(np.asarray(q_start, dtype=float))
    # Where the robot stood before each program motion that did not start where the previous
    # one ended: the program's start, and every jog of the operator at a Stop (trace.csv rows
    # "start" and "jog", so that a swept check of the trace knows where each move begins).
    jogs: list[tuple[int, str, np.ndarray]] = [(0, "start", np.asarray(q_start, dtype=float).copy())]
    program_jog = ctl.jog_to

    def jog_to(q_deg) -> None:
        jogs.append((len(ctl.trace), "jog", np.asarray(q_deg, dtype=float).copy()))
        program_jog(q_deg)

    ctl.jog_to = jog_to  # type: ignore[method-assign]
    interp = Interpreter(ctl, max_steps=5_000_000, operator=operator)
    interp.load_modules([parse_file(p) for p in modules])
    interp.set_value("trBridgePort", float(port))
    interp.set_value("trEpsilon", float(cell.probe["epsilon"]))
    interp.set_value("trMaxStep", float(cell.probe["max_step"]))
    interp.set_value("trMaxIterations", float(cell.probe["max_iterations"]))
    for name, value in (persistent or {}).items():
        interp.set_value(name, value)
    try:
        result = interp.run(entry)
    finally:
        if trace is not None:
            trace.extend(_with_jogs(ctl, jogs))
        for name in persistent or {}:
            persistent[name] = interp.value(name)
    if result.status != "exit" and result.status != "ok":
        raise DemoError(f"{entry} on the mock IRC5: {result.message}")
    if any("TriCal STOPPED" in line for line in ctl.output.lines):
        stop = ctl.output.lines[ctl.output.lines.index("TriCal STOPPED:") + 1]
        raise DemoError(f"{entry} stopped on the controller: {stop}")
    return ctl


def _with_jogs(ctl, jogs: list[tuple[int, str, np.ndarray]]) -> list:
    """The controller's trace with a row (module "operator", line 0) for the program's start
    and each jog inserted before the motion that followed it (TCP of the active tool in {0})."""
    from rapid.mock.controller import TraceRow

    out, at = [], 0
    rows = list(ctl.trace)
    tool = ctl.active_tool
    for index, kind, q in jogs:
        out += rows[at:index]
        at = index
        tcp = (ctl.kin.flange_pose(q) @ tool.tframe)[:3, 3] if tool is not None else None
        out.append(TraceRow("operator", 0, kind, tuple(float(x) for x in q),
                            None if tcp is None else tuple(float(x) for x in tcp)))
    return out + rows[at:]


#: Files of a demo work directory; one that holds any of them but no demo marker is not ours.
_DEMO_FILES = ("journal.jsonl", "setup.jsonl", "cell.toml", "model.json", "plan.csv")


def prepare_workdir(workdir: str | Path, seed: int) -> Path:
    """Check the arguments and make the work directory (refusing someone else's), with the
    previous run's journals, bridge log and trace removed."""
    wd = Path(workdir)
    if seed < 0:
        raise DemoError(f"--seed must be a non-negative integer, got {seed}")
    if wd.exists() and not wd.is_dir():
        raise DemoError(f"--workdir {wd}: exists and is not a directory")
    # The demo replaces these files; a directory that holds them but no demo marker is a real
    # cell's (or someone's) directory, whose journal must not be deleted.
    ours = [n for n in _DEMO_FILES if (wd / n).exists()]
    if ours and not ((wd / "truth.json").exists() or (wd / "demo.json").exists()):
        raise DemoError(f"--workdir {wd}: holds {', '.join(ours)} not written by trical demo; "
                        "give the demo a directory of its own")
    try:
        wd.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DemoError(f"--workdir {wd}: cannot create the directory: {exc.strerror}") from None
    for name in ("setup.jsonl", "journal.jsonl", "bridge.log", "trace.csv", "repeat.jsonl"):
        (wd / name).unlink(missing_ok=True)
    return wd


def demo_cell(wd: Path, cell: Cell) -> Cell:
    """The demo's copy of its cell (`--cell`'s or the paper's) in the work directory's cell.toml."""
    cell = cell.__class__(**{**cell.__dict__, "source": str(wd / "cell.toml")})
    (wd / "cell.toml").write_text(cell_to_toml(cell), encoding="utf-8")
    return cell


def run_campaign_stage(cell: Cell, world: SimulatedCell, serial_url: str, wd: Path, per_ball: int, seed: int,
                       q_start: np.ndarray, trace: list, out: Callable[[str], None], persistent: dict,
                       q_end: list | None = None) -> float:
    """The plan (plan.csv) and TriCalCampaign through the bridge (journal.jsonl), from the
    joints the setup left; returns the campaign's simulated robot time (s)."""
    criterion = plan_select(cell)
    made = safe_calibration_plan(cell, per_ball=per_ball, seed=seed)
    plan = made.plan
    write_plan(plan, wd / "plan.csv")
    n = len(plan)
    per = ", ".join(str(int(np.sum(made.safe.plan.ball == b))) for b in sorted(set(plan.ball.tolist())))
    how = f"selected ({criterion}) from a collision-free pool" if criterion != "random" else "drawn at random"
    out(f"plan: {len(made.safe.plan)} configurations {how} (per ball {per}), {n} rows with the reference "
        f"re-probes, in plan.csv; travel {made.safe.time_after:.0f} s; running TriCalCampaign")
    bridge = BridgeProcess(serial_url, wd / "plan.csv", wd / "journal.jsonl", wd / "bridge.log", wd / "cell.toml")
    done = [0]

    def progress(line: str) -> None:
        if " done in " in line:
            done[0] += 1
            out(f"  [{done[0]:>3}/{n}] {line.removeprefix('TriCal: ')}")
        elif "STOPPED" in line or "complete" in line:
            out("  TP| " + line)

    mods = modules_dir()
    try:
        ctl = _run_rapid(cell, world, bridge.port, [mods / "TriCal.mod", wd / "TriCalData.mod"], "TriCalCampaign",
                         q_start, progress, trace=trace, persistent=persistent)
    finally:
        bridge.stop()
    if q_end is not None:
        q_end.append(ctl.cjointt())
    return ctl.clock.now


@dataclass
class Evaluation:
    """Identification from the journal (with and without r) and validation against the truth."""

    identified: IdentificationResult
    identified_without_r: IdentificationResult
    errors: dict
    probing: dict
    sets: dict
    n_records: int
    identify_s: float
    measurements: object = None


def evaluate_stage(cell: Cell, truth: RobotModel, wd: Path, seed: int, n_target: int,
                   n_workspace: int) -> Evaluation:
    """Identify from journal.jsonl (model.json), validate both models in the target sphere and
    the whole workspace against the true robot, and sum up the probing."""
    meas = load_measurements(wd / "journal.jsonl")
    records, _ = read_journal(wd / "journal.jsonl")
    moves = np.array([rec.iterations - 1 for rec in records], dtype=float)
    last_r = np.array([np.linalg.norm(rec.r_mm) for rec in records])
    t0 = time.monotonic()
    result = identify(cell, meas, use_r=True, drift=int(is_reference(meas.config).sum()) >= 2)
    result_no_r = identify(cell, meas, use_r=False)
    write_model(result, wd / "model.json")
    identify_s = time.monotonic() - t0
    sets = validation_sets(cell, seed=seed, n_target=n_target, n_workspace=n_workspace)
    errors = {}
    for key, pl in sets.items():
        q = pl.q
        p_true = tcp(truth, q)
        errors[key] = {
            "before": error_stats(np.linalg.norm(tcp(cell.model, q) - p_true, axis=1)),
            "after": error_stats(np.linalg.norm(tcp(result.model, q) - p_true, axis=1)),
            "after_without_r": error_stats(np.linalg.norm(tcp(result_no_r.model, q) - p_true, axis=1)),
        }
    probing = {"measurements": len(records), "mean_moves": float(moves.mean()), "max_moves": int(moves.max()),
               "mean_last_r_mm": float(last_r.mean()), "max_last_r_mm": float(last_r.max()),
               "epsilon_mm": float(cell.probe["epsilon"])}
    return Evaluation(result, result_no_r, errors, probing, sets, len(records), identify_s, meas)


def write_trace_csv(wd: Path, trace: list) -> None:
    """trace.csv: every motion the mock IRC5 completed in the setup and the campaign, one row
    each (module, line, instruction, joints, TCP in {0}; `trical rapid run --trace`'s format)."""
    from rapid.mock.cli import write_trace

    write_trace(wd / "trace.csv", trace, option="trace.csv")


def check_per_ball(cell: Cell, per_ball: int) -> None:
    """Raise DemoError unless `per_ball` configurations on each of the cell's balls give more
    equations (3 per configuration) than the arm's default parameter set has parameters."""
    from calib.paramset import default_count

    from calib.robots import ROBOTS

    P, n_balls = default_count(cell.model), cell.n_balls
    least = P // (3 * n_balls) + 1
    if per_ball < least:
        arm = ROBOTS[cell.model.name]["title"] if cell.model.name in ROBOTS else cell.model.name
        raise DemoError(f"--per-ball must be at least {least} (the {P} parameters of the {arm} need more "
                        f"than {P} equations: 3 per configuration on {n_balls} balls), got {per_ball}")


def run_demo(workdir: str | Path = "trical-demo", seed: int = 0, per_ball: int = 15,
             n_target: int = 100, n_workspace: int = 500, out: Callable[[str], None] = print,
             cell: str | Path | None = None, repeat_cycles: int = 30) -> DemoResult:
    """The whole demo in `workdir`, in the cell file `cell` (default: the paper's cell)."""
    t0 = time.monotonic()
    timing: dict[str, float] = {}
    given = default_cell() if cell is None else load_cell(cell)  # a bad --cell before any file is touched
    check_per_ball(given, per_ball)
    wd = prepare_workdir(workdir, seed)
    rng = np.random.default_rng(seed)
    nominal = demo_cell(wd, given)
    truth = demo_truth(nominal, seed)
    save_model(truth, wd / "truth.json")
    world = SimulatedCell(truth, nominal, DeviceSpec.from_cell(nominal), seed=seed)
    from calib.robots import ROBOTS

    arm = ROBOTS[nominal.model.name]["title"] if nominal.model.name in ROBOTS else nominal.model.name
    out(f"TriCal demo in {wd}/ (seed {seed}): simulated {arm}, U-WAVE-R emulator, bridge, mock IRC5")

    from bridge.emulator import Emulator

    emulator = Emulator(values=world.displayed)
    url = emulator.start_pty(wd / "uwave")
    trace: list = []
    persistent = {"trRetracted": False}  # the controller's PERS state, from setup to campaign
    try:
        from calib.app.demo_setup import run_setup_stage

        setup = run_setup_stage(nominal, truth, world, url, wd, rng, trace, out, persistent)
        timing["setup_s"] = time.monotonic() - t0
        t1 = time.monotonic()
        q_after_campaign: list = []
        campaign_robot_time = run_campaign_stage(setup.cell, world, url, wd, per_ball, seed, setup.q_end, trace, out,
                                                 persistent, q_after_campaign)
        timing["campaign_s"] = time.monotonic() - t1
        # -- the repeatability test (issue 13) --------------------------------------
        from calib.app.demo_repeat import demo_json_extra, run_repeat_stage, write_demo_certificate

        t1 = time.monotonic()
        repeat = run_repeat_stage(wd, setup.cell, world, url, wd / "TriCalData.mod", q_after_campaign[0],
                                  cycles=repeat_cycles, seed=seed, out=out, trace=trace, persistent=persistent)
        timing["repeat_s"] = time.monotonic() - t1
        t1 = time.monotonic()
        ev = evaluate_stage(setup.cell, truth, wd, seed, n_target, n_workspace)
        timing["evaluate_s"] = time.monotonic() - t1
        timing["identify_s"] = ev.identify_s
    finally:
        emulator.stop()
        write_trace_csv(wd, trace)
    demo = DemoResult(wd, truth, setup.cell, setup.tcp_error_mm, ev.identified, ev.identified_without_r,
                      ev.errors, ev.probing, timing, campaign_robot_time / max(1, ev.n_records))
    from calib.app.demo_report import write_demo_report

    t1 = time.monotonic()
    write_demo_report(demo, ev.sets)
    timing["report_s"] = time.monotonic() - t1
    t1 = time.monotonic()
    cert, _, _ = write_demo_certificate(wd, setup.cell, ev.measurements, ev.identified, truth, ev.sets, repeat.result)
    timing["certificate_s"] = time.monotonic() - t1
    out(f"certificate: verdict {cert.verdict}; wrote {wd}/certificate.md and certificate.html")
    timing["total_s"] = time.monotonic() - t0
    _print_summary(demo, out)
    (wd / "demo.json").write_text(json.dumps({"seed": seed, "errors": ev.errors, "probing": ev.probing,
                                              "setup_tcp_error_mm": setup.tcp_error_mm, "timing": timing,
                                              "robot_time_per_measurement_s": demo.robot_time_s,
                                              "robot_time_total_s": setup.robot_time_s + campaign_robot_time,
                                              **demo_json_extra(world, repeat, ev.identified, cert)},
                                             indent=2) + "\n", encoding="utf-8")
    return demo


def _print_summary(demo: DemoResult, out: Callable[[str], None]) -> None:
    p = demo.probing
    out(f"probing: {p['measurements']} measurements, {p['mean_moves']:.2f} moves mean, {p['max_moves']} max "
        f"(ε = {p['epsilon_mm']} mm); simulated robot time {demo.robot_time_s:.1f} s per measurement")
    out("position errors (mm), validated against the true robot:")
    out(f"  {'':40} {'mean':>8} {'max':>8} {'std':>8} {'median':>8}")
    labels = {"target": "target sphere (400 mm)", "workspace": "whole workspace"}
    for key in ("target", "workspace"):
        for when in ("before", "after", "after_without_r"):
            s = demo.errors[key][when]
            tag = {"before": "before", "after": "after", "after_without_r": "after, r unused"}[when]
            out(f"  {labels[key] + ' ' + tag:<40} {s['mean']:8.3f} {s['max']:8.3f} {s['std']:8.3f} {s['median']:8.3f}")
    out(f"wrote {demo.workdir}/report.md, model.json, journal.jsonl, plan.csv, TriCalData.mod")

