"""What decides the demo's target-sphere max after calibration (issues 11, 12: ≤ 0.010 mm).

To first order the identified parameters err by δx = −J⁺·d (the fit absorbs d), where d (N, 3) mm is each
measurement's realised error in {W} (true TCP + R·r − ball centre) and J the identification
Jacobian (with the drift columns when the drift is identified); the TCP error at a validation
configuration is then B·δx. Two uses:

- `error_split`: a finished demo's own error split into the device's systematic part (each
  ball's radius error and the zero-setting error — the calibrator sphere's radius error on every
  stem —, both fixed in the tool frame, from the world's seeded draws) and the rest (the
  robot's stop scatter, reading noise, rounding, the indicators' error relative to their zero).
- `predicted_max`: the distribution of the target-sphere max for a plan under the demo's error
  model (calib.app.sim.DeviceSpec): white scatter per coordinate + freshly drawn ball radius and
  calibrator radius errors, over given validation samples; the fraction of draws ≤ a limit.

Units mm; joints deg. No printing.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from calib.app.sim import DeviceSpec, SimulatedCell
from calib.cell import Cell
from calib.model import RobotModel, fk, identification_jacobian


def white_sigma(device: DeviceSpec, resolution_mm: float = 0.001) -> float:
    """σ (mm) per coordinate of the demo's white measurement error: the robot's stop scatter,
    the reading noise and the indicators' rounding (uniform over one resolution step)."""
    return float(np.sqrt(device.repeatability_sigma_mm**2 + device.noise_mm**2 + resolution_mm**2 / 12.0))


def _drift_columns(n: int) -> np.ndarray:
    from calib.drift import campaign_time

    t = campaign_time(n)
    Jd = np.zeros((3 * n, 3))
    for i in range(3):
        Jd[i::3, i] = t
    return Jd


def error_map(model: RobotModel, q: np.ndarray, names, q_target: np.ndarray, drift: bool) -> np.ndarray:
    """(T, 3, 3N): the identified model's TCP error (model − truth) at joints q_target per unit
    measurement error d (true TCP + R·r − ball centre, N × 3 flattened), −B·J⁺ (first order, at
    `model`; with the drift's columns in J when `drift`)."""
    P = len(names)
    J = identification_jacobian(model, q, names, torque_geometry=False).reshape(-1, P)
    if drift:
        J = np.hstack([J, _drift_columns(len(q))])
    K = np.linalg.pinv(J)[:P]
    return -identification_jacobian(model, q_target, names, torque_geometry=False) @ K


def systematic_readings(world: SimulatedCell, ball: np.ndarray) -> np.ndarray:
    """(N, 3) mm: the readings' systematic part in the tool frame at r ≈ 0: each ball's radius
    error on every stem and the zero-setting error (`SimulatedCell.zero_error`: the indicators
    were zeroed on the calibrator, so their own error curve is 0 there)."""
    return -world.ball_radius_error[np.asarray(ball) - 1][:, None] * np.ones(3) + world.zero_error


@dataclass(frozen=True)
class ErrorSplit:
    """Target-sphere max (mm) of a demo's error and of its parts, first order; `actual` is the
    identification's own."""

    actual: float
    linear: float
    systematic: float
    zero_point: float
    rest: float
    rest_rms: float
    measurement_rms: float


def error_split(wd: str | Path, seed: int, cell: Cell, world: SimulatedCell, q_target: np.ndarray) -> ErrorSplit:
    """The split of a finished demo in `wd` (journal.jsonl, cell.toml's model as identified
    from, truth.json) whose world is `world` (the demo's seeded SimulatedCell)."""
    from calib.drift import is_reference
    from calib.identify import identify
    from calib.measurements import load_measurements
    from calib.model import load_model, tcp

    wd = Path(wd)
    truth = load_model(wd / "truth.json")
    meas = load_measurements(wd / "journal.jsonl")
    drift = int(is_reference(meas.config).sum()) >= 2
    res = identify(cell, meas, use_r=True, drift=drift)
    T = fk(truth, meas.q)
    R = T[:, :3, :3]
    d = T[:, :3, 3] + np.einsum("nij,nj->ni", R, meas.r) - cell.ball_centres[meas.ball - 1]
    G = error_map(res.model, meas.q, res.names, q_target, drift)
    sys_t = np.einsum("nij,nj->ni", R, systematic_readings(world, meas.ball))
    zero_t = np.einsum("nij,j->ni", R, world.zero_error)

    def tmax(dd: np.ndarray) -> np.ndarray:
        return np.linalg.norm(G @ dd.ravel(), axis=1)

    actual = np.linalg.norm(tcp(res.model, q_target) - tcp(truth, q_target), axis=1)
    rest = tmax(d - sys_t)
    return ErrorSplit(float(actual.max()), float(tmax(d).max()), float(tmax(sys_t).max()), float(tmax(zero_t).max()),
                      float(rest.max()), float(np.sqrt(np.mean(rest**2))), float(np.sqrt(np.mean(d**2))))


@dataclass(frozen=True)
class PredictedMax:
    """The target-sphere max (mm) over draws: median, 90th percentile, share ≤ `limit`."""

    median: float
    p90: float
    share_within: float
    limit: float


def predicted_max(cell: Cell, q: np.ndarray, ball: np.ndarray, samples: list[np.ndarray], drift: bool = True,
                  device: DeviceSpec | None = None, systematic: bool = True, draws: int = 20, seed: int = 0,
                  limit: float = 0.010, names=None) -> PredictedMax:
    """The target-sphere max for the measurements at joints q (N, 6) on balls `ball` (N,),
    `draws` error draws per validation sample (each (T, 6) joints), at the cell's nominal model;
    `systematic` adds the ball radius and zero-setting errors (drawn as the world draws them)."""
    from calib.paramset import resolve

    device = device or DeviceSpec.from_cell(cell)
    names = resolve(names, cell.model, q).names
    R = fk(cell.model, q)[:, :3, :3]
    ball = np.asarray(ball, dtype=int)
    rng = np.random.default_rng(seed)
    sigma = white_sigma(device)
    n_balls = len(cell.ball_centres)
    out = []
    for s in samples:
        G = error_map(cell.model, q, names, s, drift)
        for _ in range(int(draws)):
            d = rng.normal(0.0, sigma, (len(q), 3))
            if systematic:
                e_b = rng.uniform(-0.5, 0.5, n_balls) * device.ball_tolerance_mm
                zero = rng.uniform(-0.5, 0.5) * device.calibrator_tolerance_mm  # on every stem
                d += np.einsum("nij,nj->ni", R, -e_b[ball - 1][:, None] * np.ones(3) + zero)
            out.append(float(np.linalg.norm(G @ d.ravel(), axis=1).max()))
    m = np.array(out)
    return PredictedMax(float(np.median(m)), float(np.quantile(m, 0.9)), float(np.mean(m <= limit)), float(limit))
