"""The simulated cell: the physical world behind the mock IRC5 (issue "closed loop").

The controller commands joints with its nominal model; this world places the TCP with a
*true* robot (the nominal with errors, compliance with the payload included) and shows
the three TriCal indicators as a real device would: stems slightly misaligned to the
tool axes, zeroed on the calibrator (paper Section IV.A), ±accuracy error along each stem's
travel relative to that zero, a reading noise, 0.001 mm resolution (the emulator quantises),
a 12.7 mm stroke, balls and the calibrator's centre sphere whose diameters differ from the
nominal 0.5 inch within their tolerances, and the robot's repeatability on every stop.
Units: mm, degrees.

The zero: the set button makes each indicator read 0 on the calibrator's sphere, whose centre
is the TCP (docs/conventions.md {tool}). A ball of nominal size centred at the TCP therefore
reads the calibrator sphere's radius error on every stem (the zero-setting error; of the
indicators' own error curve only its change over that µm), and a reading y away from zero
carries the curve's error relative to zero, e(y) − e(0).
"""
from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from calib import ik
from calib.cell import DEFAULT_CALIBRATOR_TOLERANCE_MM, Cell
from calib.errors import InputError
from calib.model import RobotModel, fk
from rapid.posemath import rot_x, rot_z

#: Channel → tool axis mapping and signs of the simulated device's wiring (bridge settings).
DEVICE_CHANNELS = (1, 2, 3)
DEVICE_SIGNS = (1, 1, -1)


@dataclass(frozen=True)
class DeviceSpec:
    """The TriCal device and cell tolerances (mm, deg)."""

    misalignment_deg: float = 0.3  # each stem's direction vs its tool axis
    accuracy_mm: float = 0.003  # indicator accuracy (peak error along the stroke)
    noise_mm: float = 0.0005  # reading noise, one sigma
    stroke_mm: float = 12.7
    ball_tolerance_mm: float = 0.0025  # ± diameter tolerance of the precision balls
    #: ± diameter tolerance of the calibrator's centre sphere, on which the indicators are zeroed.
    calibrator_tolerance_mm: float = DEFAULT_CALIBRATOR_TOLERANCE_MM
    #: σ per axis (mm) of the isotropic Gaussian scatter of the TCP at every stop; the default
    #: makes ISO 9283 RP ≈ 0.01 mm (the IRB 120's rating), RP = RP_PER_SIGMA·σ in theory.
    repeatability_sigma_mm: float = 0.01 / 3.0 / np.sqrt(3.0)
    contact_mm: float = 6.0  # farther than this from every ball, the stems hang free
    #: Thermal warm-up: every link length a_i, d_i grows by warmup·(1 − exp(−t/τ)) (relative).
    warmup: float = 0.0
    warmup_time_s: float = 1800.0  # τ of the first-order warm-up
    #: A TCP offset growing linearly with time, mm per hour in {W} (a drift of any cause).
    drift_mm_per_h: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def from_cell(cls, cell: Cell) -> "DeviceSpec":
        keys = {"misalignment": "misalignment_deg", "accuracy": "accuracy_mm", "noise": "noise_mm",
                "stroke": "stroke_mm", "repeatability": "repeatability_sigma_mm", "warmup": "warmup",
                "warmup_time": "warmup_time_s", "calibrator_tolerance": "calibrator_tolerance_mm"}
        values = {}
        for k, v in cell.device.items():
            where = f"{cell.source}: [device] {k}"
            if k == "drift":
                if not isinstance(v, list) or len(v) != 3 or not all(_finite(x) for x in v):
                    raise InputError(f"{where}: expected [x, y, z] mm/h, got {v!r}")
                values["drift_mm_per_h"] = tuple(float(x) for x in v)
            elif k in keys:
                if not _finite(v):
                    raise InputError(f"{where}: expected a finite number, got {v!r}")
                if k in ("repeatability", "warmup") and v < 0 or k == "warmup_time" and v <= 0:
                    raise InputError(f"{where}: must be {'> 0' if k == 'warmup_time' else '≥ 0'}, got {v!r}")
                values[keys[k]] = float(v)
        return cls(**values)


def _finite(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and bool(np.isfinite(v))


#: ISO 9283 RP = l̄ + 3·S_l of an isotropic Gaussian scatter with σ per axis: l/σ is chi with
#: 3 degrees of freedom, mean 2·sqrt(2/π), variance 3 − 8/π.
RP_PER_SIGMA = 2.0 * np.sqrt(2.0 / np.pi) + 3.0 * np.sqrt(3.0 - 8.0 / np.pi)

#: The world's clock advances by this much per stop (s): the simulation's time base for the
#: warm-up and the drift (a probing stop with its moves takes a few seconds on an IRB 120).
STOP_TIME_S = 3.0


def _misaligned_axes(rng: np.random.Generator, angle_deg: float) -> np.ndarray:
    """Rows: unit stem directions in the tool frame, each tilted by `angle_deg` off its axis."""
    axes = np.eye(3)
    out = np.empty((3, 3))
    for i in range(3):
        perp = np.cross(axes[i], rng.normal(size=3))
        perp /= np.linalg.norm(perp)
        t = np.radians(angle_deg)
        out[i] = np.cos(t) * axes[i] + np.sin(t) * perp
    return out


class SimulatedCell:
    """The world: a true robot at the commanded joints, the cell's N balls, the TriCal device.

    The mock controller calls `on_motion(q)` after each motion; the U-WAVE emulator calls
    `displayed()` for the channels' values. Thread-safe (the emulator runs in a thread).
    """

    def __init__(self, truth: RobotModel, cell: Cell, device: DeviceSpec | None = None, seed: int = 0):
        self.truth = truth
        self.cell = cell
        self.device = device or DeviceSpec.from_cell(cell)
        self.rng = np.random.default_rng(seed)
        d = self.device
        self.stems = _misaligned_axes(self.rng, d.misalignment_deg)
        # A smooth, fixed error curve e(x) per indicator over its spindle position x: amplitude ≤
        # accuracy, random phase/period; x = 0 where it was zeroed, so it shows e(x) − e(0).
        self.err_amp = self.rng.uniform(0.3, 1.0, 3) * d.accuracy_mm
        self.err_period = self.rng.uniform(0.5, 2.0, 3)
        self.err_phase = self.rng.uniform(0, 2 * np.pi, 3)
        # Radius difference of each precision ball from the nominal 0.5 inch.
        self.balls = cell.ball_centres
        self.ball_radius_error = self.rng.uniform(-0.5, 0.5, len(self.balls)) * d.ball_tolerance_mm
        # The calibrator sphere's: drawn from a stream of its own, so that every other draw of
        # the world (and of an earlier version of it) stays what it is for the same seed.
        zero_rng = np.random.default_rng([int(seed), 1])
        self.calibrator_radius_error = float(zero_rng.uniform(-0.5, 0.5) * d.calibrator_tolerance_mm)
        self._lock = threading.Lock()
        self.q = np.zeros(6)
        self._stop_offset = np.zeros(3)
        self.stops = 0

    # -- the robot ------------------------------------------------------------------
    def on_motion(self, q_deg) -> None:
        """The robot has stopped at joints `q_deg`: scatter the TCP by the repeatability."""
        with self._lock:
            self.q = np.array(q_deg, dtype=float)
            self._stop_offset = self.rng.normal(0.0, self.device.repeatability_sigma_mm, 3)
            self.stops += 1

    @property
    def time_s(self) -> float:
        """The world's time (s): STOP_TIME_S per stop so far."""
        return self.stops * STOP_TIME_S

    def robot_at(self, t_s: float) -> RobotModel:
        """The true robot at time t: link lengths a_i, d_i × (1 + warmup·(1 − exp(−t/τ)))."""
        d = self.device
        if d.warmup == 0.0:
            return self.truth
        grow = 1.0 + d.warmup * (1.0 - np.exp(-t_s / d.warmup_time_s))
        return self.truth.replace(a=np.asarray(self.truth.a) * grow, d=np.asarray(self.truth.d) * grow)

    def drift_offset(self, t_s: float) -> np.ndarray:
        """The linear TCP drift at time t, mm in {W}."""
        return np.asarray(self.device.drift_mm_per_h, dtype=float) * (t_s / 3600.0)

    def tool_pose(self) -> np.ndarray:
        """True T_tool^W at the current stop (mm): repeatability scatter, warm-up and drift."""
        with self._lock:
            t = self.time_s
            T = fk(self.robot_at(t), self.q)[0]
            T[:3, 3] += self._stop_offset + self.drift_offset(t)
            return T

    # -- the device ----------------------------------------------------------------
    @property
    def zero_error(self) -> np.ndarray:
        """(3,) mm: what the zero-set stems read with a nominal ball centred at the TCP: the
        calibrator sphere's radius error on each (zeroed on a larger sphere, a nominal ball
        reads farther)."""
        return np.full(3, self.calibrator_radius_error)

    def readings(self) -> np.ndarray | None:
        """Ideal-plus-errors indicator readings r (3,) in mm along the stems (tool frame),
        the displacement towards the nearest ball's centre; None if no ball is in contact."""
        r = self._stem_readings(self.tool_pose())
        if r is None:
            return None
        with self._lock:
            r = r + self.rng.normal(0.0, self.device.noise_mm, 3)
        return r

    def readings_at(self, q_deg) -> np.ndarray | None:
        """`readings` at joints q (deg) without the stop's scatter and the reading noise (the
        world's state and random draws untouched): what the device would show on average."""
        with self._lock:
            t = self.time_s
        T = fk(self.robot_at(t), np.asarray(q_deg, dtype=float))[0]
        T[:3, 3] += self.drift_offset(t)
        return self._stem_readings(T)

    def _stem_readings(self, T: np.ndarray) -> np.ndarray | None:
        """Readings (3,) mm of the stems with the true tool pose T (4, 4), before the noise."""
        p, R = T[:3, 3], T[:3, :3]
        dist = np.linalg.norm(self.balls - p, axis=1)
        b = int(np.argmin(dist))
        if dist[b] > self.device.contact_mm:
            return None
        delta_tool = R.T @ (self.balls[b] - p)
        # Each spindle's travel from where it was zeroed: a larger ball meets every stem earlier
        # (reads nearer), a larger calibrator sphere had pushed it back further at the zero.
        y = self.stems @ delta_tool - self.ball_radius_error[b] + self.zero_error
        curve = np.sin(2 * np.pi * y / self.err_period + self.err_phase) - np.sin(self.err_phase)
        return y + self.err_amp * curve

    def displayed(self) -> list[float]:
        """What the three indicators display (mm), in channel order, with the wiring signs.
        A stem hanging free shows its extended end (the emulator clamps to the stroke)."""
        r = self.readings()
        half = self.device.stroke_mm / 2
        if r is None:
            r = np.full(3, half + 1.0)
        return [float(s * v) for s, v in zip(DEVICE_SIGNS, r)]

    # -- the operator ---------------------------------------------------------------
    def jog_near_ball(self, ball: int, q_near, offset_mm: float = 2.0,
                      max_mm: float | None = None) -> np.ndarray:
        """Joints (physical = encoder) that an operator jogging by eye would leave: the true
        TCP a few mm off ball `ball` (1..N) (`offset_mm` rms, at most `max_mm` when given),
        device orientation of the nominal pose near `q_near`. Returns joints in degrees."""
        T_nom = fk(self.cell.model, np.asarray(q_near, dtype=float))[0]
        T = T_nom.copy()
        off = self.rng.normal(size=3) * offset_mm / np.sqrt(3)
        if max_mm is not None and np.linalg.norm(off) > max_mm:
            off *= max_mm / np.linalg.norm(off)
        T[:3, 3] = self.balls[ball - 1] + off
        return ik.solve(self.truth, T, q_near=q_near)


def upright_orientation(spin_deg: float, tilt_deg: float = 0.0, tilt_dir_deg: float = 0.0,
                        body_direction=(-1.0, -1.0, -1.0)) -> np.ndarray:
    """R_W_tool whose device body direction (tool frame) points up, tilted by `tilt_deg` and
    spun by `spin_deg` about it."""
    b = np.asarray(body_direction, dtype=float)
    b /= np.linalg.norm(b)
    # Rotation taking b to +z (Rodrigues), then tilt and spin.
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(b, z)
    s, c = np.linalg.norm(v), float(b @ z)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    R_align = np.eye(3) + K + K @ K * ((1 - c) / s**2)
    R_tilt = rot_z(tilt_dir_deg) @ rot_x(tilt_deg) @ rot_z(-tilt_dir_deg)
    return R_tilt @ rot_z(spin_deg) @ R_align


__all__ = ["DeviceSpec", "SimulatedCell", "upright_orientation", "DEVICE_CHANNELS", "DEVICE_SIGNS"]


def probe_in_python(world: SimulatedCell, controller: RobotModel, q_start, epsilon: float = 0.010,
                    max_iterations: int = 10) -> tuple[np.ndarray, np.ndarray, int]:
    """The closed loop of Section IV.C without the controller: what TriCal.mod does, for
    tests and studies. The controller's model moves its believed TCP by r along its believed
    tool axes; the world answers with the true robot. Returns (joints, last r, moves)."""
    q = np.asarray(q_start, dtype=float)
    world.on_motion(q)
    r = world.readings()
    moves = 0
    while r is None or np.linalg.norm(r) >= epsilon:
        if r is None:
            raise RuntimeError("no ball in contact")
        if moves >= max_iterations:
            raise RuntimeError(f"no convergence after {moves} moves (|r| = {np.linalg.norm(r):.4f} mm)")
        T = fk(controller, q)[0]
        T[:3, 3] += T[:3, :3] @ r
        q = ik.solve(controller, T, q_near=q)
        world.on_motion(q)
        r = world.readings()
        moves += 1
    return q, r, moves


def closed_loop_measurements(world: SimulatedCell, controller: RobotModel, plan, resolution_mm: float = 0.001):
    """Every row of `plan` probed by `probe_in_python` (the controller's model), the final
    readings quantised like the U-WAVE emulator: the campaign's Measurements without the
    bridge and the mock controller (tests and studies)."""
    from calib.measurements import measurements_from_arrays

    qs, rs = [], []
    for row in plan:
        q, r, _ = probe_in_python(world, controller, row.q)
        qs.append(q)
        rs.append(np.round(r / resolution_mm) * resolution_mm)
    return measurements_from_arrays(plan.ball, qs, rs, plan.config, source="<simulated campaign>")
