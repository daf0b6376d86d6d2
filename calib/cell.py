"""The calibration cell (docs/conventions.md §6.1) and the ball frame {W} (docs/conventions.md §4)."""
from __future__ import annotations

import datetime as _dt
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from bridge.numbers import check_integer, check_number
from calib.balls import BallLayout, frame_from_points, layout, parse_balls, triangle
from calib.files import read_text
from calib.errors import InputError
from calib.geometry import GEOMETRY_KEYS, CellGeometry, geometry_to_toml, parse_geometry
from calib.model import BASE_NAMES, TOOL_NAMES, RobotModel, parse_joint_map
from calib.robots import ROBOT_NAMES, catalogue_model
from calib.toml_edit import format_value as _toml_value

DEFAULT_BALLS = {"d12": 300.0, "d13": 300.0, "d23": 300.0}
DEFAULT_PROBE = {"epsilon": 0.010, "max_step": 5.0, "max_iterations": 10}
#: `trical setup`'s plausibility limits (docs/conventions.md §12): the ball frame's normal
#: from the robot's z axis (deg), the measured base from the cell's first guess (mm, deg).
DEFAULT_SETUP = {"max_tilt": 20.0, "max_base_shift": 100.0, "max_base_turn": 20.0}

#: Every table and key a cell file may hold (others are refused, to catch typos).
CELL_KEYS: dict[str, set[str]] = {
    "balls": {"d12", "d13", "d23", "dij", "centres", "sigma"},  # dij: any pair i < j (calib.balls)
    "base": set(BASE_NAMES),
    "tool": set(TOOL_NAMES),
    "payload": {"mass", "cog"},
    "robot": {"model", "link", "joint_map"},
    "probe": {"epsilon", "max_step", "max_iterations"},
    "plan": {"cone", "body_direction", "per_ball", "seed", "reference_every", "drift_warning", "select"},
    "device": {"misalignment", "resolution", "accuracy", "stroke", "noise", "repeatability", "warmup",
               "warmup_time", "drift", "calibrator_tolerance"},
    "bridge": {"host", "port"},
    "certificate": {"robot_model", "robot_serial", "controller", "robotware", "ball_certificate", "date",
                    "temperature", "operator", "max_error", "max_rp", "max_drift", "zero_uncertainty"},
    "setup": set(DEFAULT_SETUP),
    "target": {"centre", "diameter"},
    "geometry": set(GEOMETRY_KEYS),
    "repeatability": {"start"},
}
#: Keys a cell *file* must state: the facts of the real cell (docs/conventions.md §6.1). Every
#: other key has a documented default; these have none, or a file left empty would silently be
#: the paper's cell (`default_cell`, for simulations only).
REQUIRED_KEYS: dict[str, tuple[str, ...]] = {
    "balls": ("d12", "d13", "d23"),
    "base": tuple(BASE_NAMES),
    "tool": tuple(TOOL_NAMES),
    "payload": ("mass", "cog"),
}
#: [certificate] keys that are numbers (°C, mm); the others are text.
CERTIFICATE_NUMBERS = {"temperature", "max_error", "max_rp", "max_drift", "zero_uncertainty"}
#: ± diameter tolerance (mm) of the calibrator's centre sphere, on which the indicators are zeroed
#: (`[device] calibrator_tolerance`): the paper's calibrator holds a 0.5-inch precision ball like the
#: platform's, ±0.0025 mm (paper Sections III.B, VI; ABMA grade 25, ±0.0001 in).
DEFAULT_CALIBRATOR_TOLERANCE_MM = 0.0025
#: The target workspace of plan selection and evaluation: a sphere about the balls' centroid.
DEFAULT_TARGET_DIAMETER_MM = 400.0
LINK_KEYS = {"alpha", "beta", "a", "d", "theta", "c", "mass", "cog", "limits"}


def ball_centres(d12: float, d13: float, d23: float) -> np.ndarray:
    """Ball centres (3, 3) in {W}, mm (eq. 6–10). Raises if the distances form no triangle."""
    return triangle(d12, d13, d23)


@dataclass(frozen=True)
class Cell:
    """One calibration cell: ball distances, nominal robot (with base, tool, payload), probing."""

    balls: dict[str, float]
    model: RobotModel
    probe: dict[str, float]
    plan: dict[str, Any] = field(default_factory=dict)
    device: dict[str, Any] = field(default_factory=dict)
    bridge: dict[str, Any] = field(default_factory=dict)
    source: str = "<cell>"
    setup: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_SETUP))
    target: dict[str, Any] = field(default_factory=dict)
    geometry: CellGeometry | None = None  # docs/conventions.md §11; None: not parsed (old callers)
    certificate: dict[str, Any] = field(default_factory=dict)
    #: [repeatability] start: TriCalRepeat's start pose (6 joints, deg); absent: calib.repeatroute.start_pose chooses.
    repeatability: dict[str, Any] = field(default_factory=dict)

    @property
    def ball_layout(self) -> BallLayout:
        """The N ball centres in {W} and their covariance (calib.balls)."""
        return layout(self.balls)

    @property
    def ball_centres(self) -> np.ndarray:
        """(N, 3) ball centres in {W}, mm; N = 3 for the paper's cell."""
        return self.ball_layout.centres

    @property
    def n_balls(self) -> int:
        return self.ball_layout.n

    def ball_distance(self, i: int, j: int) -> float:
        """Centre distance between balls i and j (1-based), mm."""
        c = self.ball_centres
        return float(np.linalg.norm(c[i - 1] - c[j - 1]))

    @property
    def ball_centroid(self) -> np.ndarray:
        return self.ball_centres.mean(axis=0)

    @property
    def target_sphere(self) -> tuple[np.ndarray, float]:
        """The target workspace ([target]): centre (3,) in {W} mm (default the balls'
        centroid) and radius mm (default 200: a 400 mm sphere)."""
        centre = self.target.get("centre")
        centre = self.ball_centroid if centre is None else np.asarray(centre, dtype=float)
        return centre, float(self.target.get("diameter", DEFAULT_TARGET_DIAMETER_MM)) / 2.0


def _number(value: Any, where: str) -> float:
    return check_number(value, where, InputError)


def _triple(value: Any, where: str) -> list[float]:
    if not isinstance(value, list) or len(value) != 3:
        raise InputError(f"{where}: expected [x, y, z], got {value!r}")
    return [_number(v, f"{where}[{i}]") for i, v in enumerate(value)]


def cell_from_dict(data: Mapping[str, Any], source: str = "<cell>") -> Cell:
    """Validate and build a Cell from parsed TOML; errors name the file and the key. Keys left
    out take the paper cell's values: a cell *file* must state `REQUIRED_KEYS` (`load_cell`)."""
    for table, value in data.items():
        if table not in CELL_KEYS:
            raise InputError(f"{source}: unknown table [{table}] (known: {', '.join(sorted(CELL_KEYS))})")
        if not isinstance(value, Mapping):
            raise InputError(f"{source}: [{table}] must be a table")
        for key in value:
            if table != "balls" and key not in CELL_KEYS[table]:  # [balls]: calib.balls.parse_balls
                raise InputError(f"{source}: [{table}] unknown key {key!r} (known: {', '.join(sorted(CELL_KEYS[table]))})")
    robot = data.get("robot", {})
    model_name = robot.get("model", "irb120")
    if not isinstance(model_name, str) or model_name not in ROBOT_NAMES:
        raise InputError(f"{source}: [robot] model: unknown robot {model_name!r} (known: {', '.join(ROBOT_NAMES)}; "
                         f"`trical robots` lists them)")
    model = catalogue_model(model_name)
    links = robot.get("link", [])
    if not isinstance(links, list) or len(links) > 6:
        raise InputError(f"{source}: [[robot.link]]: expected at most 6 link tables")
    arrays = {k: np.array(getattr(model, k))
              for k in ("alpha", "beta", "a", "d", "theta", "c", "link_mass", "link_com", "joint_limits")}
    for i, link in enumerate(links):
        if not isinstance(link, Mapping):
            raise InputError(f"{source}: [[robot.link]] #{i + 1}: expected a table, got {link!r}")
        for key, value in link.items():
            where = f"{source}: [[robot.link]] #{i + 1} key {key!r}"
            if key not in LINK_KEYS:
                raise InputError(f"{where}: unknown key (known: {', '.join(sorted(LINK_KEYS))})")
            if key == "cog":
                arrays["link_com"][i] = _triple(value, where)
            elif key == "limits":
                if not isinstance(value, list) or len(value) != 2:
                    raise InputError(f"{where}: expected [min, max] in deg, got {value!r}")
                lo, hi = (_number(v, f"{where}[{k}]") for k, v in enumerate(value))
                if not lo < hi:
                    raise InputError(f"{where}: expected [min, max] with min < max, got {value!r}")
                arrays["joint_limits"][i] = (lo, hi)
            elif key == "mass":
                arrays["link_mass"][i] = _number(value, where)
                if arrays["link_mass"][i] < 0:
                    raise InputError(f"{where}: must be ≥ 0 kg, got {value!r}")
            else:
                arrays[key][i] = _number(value, where)
    base = np.array(model.base)
    for i, name in enumerate(BASE_NAMES):
        if name in data.get("base", {}):
            base[i] = _number(data["base"][name], f"{source}: [base] {name}")
    tool = np.array(model.tool)
    for i, name in enumerate(TOOL_NAMES):
        if name in data.get("tool", {}):
            tool[i] = _number(data["tool"][name], f"{source}: [tool] {name}")
    payload = data.get("payload", {})
    mass = _number(payload.get("mass", model.payload_mass), f"{source}: [payload] mass")
    if mass < 0:
        raise InputError(f"{source}: [payload] mass: must be ≥ 0, got {mass}")
    cog = _triple(payload.get("cog", list(model.payload_cog)), f"{source}: [payload] cog")
    joint_map = parse_joint_map(robot.get("joint_map"), f"{source}: [robot] joint_map")
    model = model.replace(base=base, tool=tool, payload_mass=mass, payload_cog=np.array(cog), joint_map=joint_map,
                          **arrays)
    balls = parse_balls(data.get("balls", {}), DEFAULT_BALLS, _number, f"{source}: [balls]")
    probe = dict(DEFAULT_PROBE)
    for key, value in data.get("probe", {}).items():
        probe[key] = _number(value, f"{source}: [probe] {key}")
        if probe[key] <= 0:
            raise InputError(f"{source}: [probe] {key}: must be > 0, got {value!r}")
    if probe["max_iterations"] != int(probe["max_iterations"]):
        raise InputError(f"{source}: [probe] max_iterations: expected a whole number, got {probe['max_iterations']!r}")
    probe["max_iterations"] = int(probe["max_iterations"])
    certificate = {}
    for key, value in data.get("certificate", {}).items():
        where = f"{source}: [certificate] {key}"
        if key in CERTIFICATE_NUMBERS:
            certificate[key] = _number(value, where)
            if key == "zero_uncertainty" and certificate[key] < 0:
                raise InputError(f"{where}: must be ≥ 0 mm, got {value!r}")
            if key not in ("temperature", "zero_uncertainty") and certificate[key] <= 0:
                raise InputError(f"{where}: must be > 0 mm, got {value!r}")
        elif key == "date" and isinstance(value, (_dt.date, _dt.datetime)):
            certificate[key] = value.isoformat()
        elif isinstance(value, str):
            certificate[key] = value
        else:
            raise InputError(f"{where}: expected a string, got {value!r}")
    setup = dict(DEFAULT_SETUP)
    for key, value in data.get("setup", {}).items():
        setup[key] = _number(value, f"{source}: [setup] {key}")
        if setup[key] <= 0:
            raise InputError(f"{source}: [setup] {key}: must be > 0, got {value!r}")
    device = {}
    for key, value in data.get("device", {}).items():
        if key == "drift":  # mm/h per {W} axis, any sign (the simulated cell, docs/conventions.md §6.1)
            device[key] = _triple(value, f"{source}: [device] drift")
            continue
        device[key] = _number(value, f"{source}: [device] {key}")
        if device[key] < 0 or (key in ("stroke", "warmup_time") and device[key] == 0):
            positive = key in ("stroke", "warmup_time")
            raise InputError(f"{source}: [device] {key}: must be {'> 0' if positive else '≥ 0'}, got {value!r}")
    bridge = dict(data.get("bridge", {}))
    if "host" in bridge and (not isinstance(bridge["host"], str) or not bridge["host"].strip()):
        raise InputError(f"{source}: [bridge] host: expected a host name or address (a string), got {bridge['host']!r}")
    if "port" in bridge:
        port = check_integer(bridge["port"], f"{source}: [bridge] port", InputError)
        if not 1 <= port <= 65535:
            raise InputError(f"{source}: [bridge] port: expected a TCP port 1..65535, got {port}")
    target: dict[str, Any] = {}
    tdata = data.get("target", {})
    if "centre" in tdata:
        target["centre"] = _triple(tdata["centre"], f"{source}: [target] centre")
    if "diameter" in tdata:
        target["diameter"] = _number(tdata["diameter"], f"{source}: [target] diameter")
        if target["diameter"] <= 0:
            raise InputError(f"{source}: [target] diameter: must be > 0 mm, got {tdata['diameter']!r}")
    select = data.get("plan", {}).get("select")
    if select is not None:
        from calib.selection import SELECTIONS

        if select not in SELECTIONS:
            raise InputError(f"{source}: [plan] select: expected one of {', '.join(SELECTIONS)}, got {select!r}")
    geometry = parse_geometry(data.get("geometry"), model.tool, source)
    repeat = _repeatability(data.get("repeatability", {}), model, source)
    return Cell(balls=balls, model=model, probe=probe, plan=dict(data.get("plan", {})),
                device=device, bridge=bridge, source=source, setup=setup, target=target, geometry=geometry,
                certificate=certificate, repeatability=repeat)


def _repeatability(table: Mapping[str, Any], model, source: str) -> dict[str, Any]:
    """[repeatability]: `start` = 6 joint angles (deg) inside the joint limits."""
    out: dict[str, Any] = {}
    if "start" in table:
        where = f"{source}: [repeatability] start"
        value = table["start"]
        if not isinstance(value, list) or len(value) != 6:
            raise InputError(f"{where}: expected 6 joint angles [q1, ..., q6] in deg, got {value!r}")
        q = [_number(v, where) for v in value]
        lim = np.asarray(model.joint_limits, dtype=float)
        bad = [i for i in range(6) if not lim[i, 0] <= q[i] <= lim[i, 1]]
        if bad:
            i = bad[0]
            raise InputError(f"{where}: q{i + 1} = {q[i]:g} deg is outside the joint limits "
                             f"[{lim[i, 0]:g}, {lim[i, 1]:g}]")
        out["start"] = q
    return out


def load_cell(path: str | Path) -> Cell:
    """Read a cell TOML file. Bad TOML, a bad value or a missing `REQUIRED_KEYS` key: InputError
    naming the file and the key/line."""
    path = Path(path)
    text = read_text(path, "cell TOML file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: malformed TOML: {exc}") from None
    cell = cell_from_dict(data, source=str(path))  # wrong values first, then missing keys
    required = dict(REQUIRED_KEYS)
    if isinstance(data.get("balls"), Mapping) and "centres" in data["balls"]:
        del required["balls"]  # CMM centres instead of the ballbar distances (§4)
    missing = ["[" + table + "] " + ", ".join(k for k in keys if k not in data.get(table, {}))
               for table, keys in required.items() if any(k not in data.get(table, {}) for k in keys)]
    if missing:
        raise InputError(f"{path}: missing {'; '.join(missing)}: a cell file states the real cell's ball "
                         f"distances, nominal base (a first guess will do), TriCal tool and payload; they "
                         f"have no default (docs/conventions.md §6.1)")
    return cell


def default_cell() -> Cell:
    """The paper's cell: 300 mm ball triangle, Table II base and tool, the 1.7 kg device."""
    return cell_from_dict({}, source="<paper cell>")


def cell_to_toml(cell: Cell) -> str:
    """The cell as TOML text (round-trips through `cell_from_dict`)."""
    m = cell.model
    lines = ["# TriCal cell file (docs/conventions.md §6.1): mm, deg, kg", "", "[balls]"]
    lines += [f"{k} = {_toml_value(v if k == 'centres' else float(v))}" for k, v in cell.balls.items()]
    lines += ["", "[base]"] + [f"{n} = {_toml_value(float(v))}" for n, v in zip(BASE_NAMES, m.base)]
    lines += ["", "[tool]"] + [f"{n} = {_toml_value(float(v))}" for n, v in zip(TOOL_NAMES, m.tool)]
    lines += ["", "[payload]", f"mass = {_toml_value(m.payload_mass)}", f"cog = {_toml_value([float(x) for x in m.payload_cog])}"]
    name = m.name if m.name in ROBOT_NAMES else "irb120"
    lines += ["", "[robot]", f'model = "{name}"']
    if m.has_joint_map:
        lines.append("joint_map = [" + ", ".join(_toml_value([float(v) for v in row]) for row in m.joint_map) + "]")
    # [[robot.link]] overrides: the rows that differ from the built-in model (tables are
    # positional, so every row up to the last differing one gets a table, maybe empty).
    nominal = catalogue_model(name)
    fields = {"alpha": "alpha", "beta": "beta", "a": "a", "d": "d", "theta": "theta", "c": "c", "mass": "link_mass",
              "cog": "link_com", "limits": "joint_limits"}
    links = [{key: getattr(m, attr)[i] for key, attr in fields.items()
              if not np.array_equal(getattr(m, attr)[i], getattr(nominal, attr)[i])} for i in range(6)]
    while links and not links[-1]:
        links.pop()
    for link in links:
        lines += ["", "[[robot.link]]"] + [f"{k} = {_toml_value(v if k in ('cog', 'limits') else float(v))}"
                                           for k, v in link.items()]
    lines += ["", "[probe]"] + [f"{k} = {_toml_value(v)}" for k, v in cell.probe.items()]
    if cell.setup != DEFAULT_SETUP:
        lines += ["", "[setup]"] + [f"{k} = {_toml_value(float(v))}" for k, v in cell.setup.items()]
    for table in ("plan", "device", "bridge", "target", "certificate", "repeatability"):
        values = getattr(cell, table)
        if values:
            lines += ["", f"[{table}]"] + [f"{k} = {_toml_value(v)}" for k, v in values.items()]
    if cell.geometry is not None:
        lines += geometry_to_toml(cell.geometry.table, _toml_value)
    return "\n".join(lines) + "\n"
