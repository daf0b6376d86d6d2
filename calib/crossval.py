"""Hold-out validation without a tracker: k-fold cross-validation of the identification and
the estimated TCP error over the target sphere.

The measurements are split into k folds (seeded, balanced over the balls); each fold is
predicted by the model identified from the other k − 1: the predicted ball position of a
held-out measurement is `tcp(q) + R·r` (docs/conventions.md §5, plus the fold's drift `v·t`
when identified with the drift model), its error the distance from the ball centre.

The error level σ (per coordinate, mm) from the held-out errors: for least squares a held-out
coordinate's error has E[e²] = σ²(1 + h), h its leverage `J_test (J_trainᵀJ_train)⁻¹ J_testᵀ`
(computed exactly per fold), so σ̂² = Σ‖e‖² / Σ_f (3·n_f + trace of the fold's leverages). A
held-out error also holds whatever the model misses at the balls; it raises σ̂ (the estimate
is then conservative), unlike the training residuals, which the fit absorbs.

The TCP error over the target sphere (`target_error_estimate`): the parameter error δp of the
full identification has covariance C = σ̂²(JᵀJ)⁻¹; the mean squared TCP error over target
configurations is Q = δpᵀ M δp, M = mean J_iᵀJ_i, so E[Q] = trace(M C), the estimate. Q
itself is a sum Σ λ_j z_j² (λ the eigenvalues of M C, z standard normal): a different draw of
the same campaign gives another Q; its quantiles (from seeded draws of z) give the interval of
the realised RMS, its effective degrees of freedom are (Σλ)²/Σλ². One error no hold-out can
see is added as a type B term: the device's zero point in the tool frame is a constant
tool-frame offset o, which the tool translation absorbs exactly and which then moves every TCP
by o; Q gains the eigenvalues of o's covariance (its principal variances). The indicators are
zeroed on the calibrator (paper Section IV.A), so their own error is 0 there and o is what the
zero-setting leaves: the calibrator sphere's radius error h, the same on the three stems, o =
h·(1, 1, 1), h uniform within ±`[device] calibrator_tolerance`/2, one principal standard
uncertainty tolerance/2 along (1, 1, 1)/√3 (`zero_uncertainty`; `[certificate]
zero_uncertainty` u replaces it by u on each tool axis). Nothing in the measurements tells
where in that interval this campaign's error lies: δp is independent of the residuals
(Gaussian least squares), so no estimate without a reference instrument can do better than
that interval (docs/validation.md).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from calib.cell import DEFAULT_CALIBRATOR_TOLERANCE_MM, Cell
from calib.errors import CalibError, InputError
from calib.identify import IdentificationResult, identify, measured_positions
from calib.measurements import Measurements
from calib.model import identification_jacobian

#: Central probability of the interval of the realised target-sphere RMS.
TARGET_INTERVAL = 0.90
#: Draws of the realised target-sphere error for its interval (quantiles to about 1 %).
INTERVAL_DRAWS = 20000


@dataclass(frozen=True)
class CrossValidation:
    """k-fold results (mm): per measurement the held-out error, per fold its RMS."""

    k: int
    fold: np.ndarray            # (N,) fold of each measurement, 0..k-1
    errors: np.ndarray          # (N, 3) predicted − true ball centre, held out
    fold_rms_mm: np.ndarray     # (k,)
    rms_mm: float               # RMS length of the held-out errors
    training_rms_mm: float      # RMS length of the folds' training residuals
    model_rms_mm: float         # sqrt(max(0, (rms² − training²) / 2)): the model's share
    sigma_mm: float = 0.0       # per-coordinate error level from the held-out errors (leverage-exact)
    sigma_weight: float = 0.0   # Σ_f (3·n_f + leverage): the σ̂² denominator, for pooling
    models: tuple = ()          # the k fold models (RobotModel), fold order

    def to_dict(self) -> dict:
        return {"k": self.k, "rms_mm": self.rms_mm, "training_rms_mm": self.training_rms_mm,
                "model_rms_mm": self.model_rms_mm, "sigma_mm": self.sigma_mm,
                "fold_rms_mm": [float(v) for v in self.fold_rms_mm],
                "max_mm": float(np.linalg.norm(self.errors, axis=1).max())}


def folds(meas: Measurements, k: int, seed: int = 0) -> np.ndarray:
    """Fold of each measurement: per ball a seeded shuffle dealt round-robin over the k folds."""
    if isinstance(k, bool) or not isinstance(k, int) or k < 2:
        raise InputError(f"k-fold cross-validation needs k ≥ 2, got {k!r}")
    if k > meas.n:
        raise InputError(f"{meas.source}: k = {k} folds for {meas.n} measurements")
    rng = np.random.default_rng(seed)
    out = np.empty(meas.n, dtype=int)
    offset = 0
    for b in range(1, max(3, int(meas.ball.max())) + 1):
        idx = np.flatnonzero(meas.ball == b)
        rng.shuffle(idx)
        out[idx] = (np.arange(idx.size) + offset) % k
        offset += idx.size
    return out


def _design(model, q: np.ndarray, names, t: np.ndarray | None) -> np.ndarray:
    """The identification Jacobian (3N, P[+3]) of `calib.identify.solve_positions` at `q`."""
    J = identification_jacobian(model, q, names, torque_geometry=False).reshape(-1, len(names))
    if t is None:
        return J
    Jd = np.zeros((J.shape[0], 3))
    for i in range(3):
        Jd[i::3, i] = t
    return np.hstack([J, Jd])


def leverage(J_train: np.ndarray, J_test: np.ndarray) -> float:
    """trace(J_test (J_trainᵀJ_train)⁻¹ J_testᵀ): the held-out rows' summed leverage (column-
    scaled, through the triangular factor of J_train)."""
    from scipy.linalg import solve_triangular

    col = np.linalg.norm(J_train, axis=0)
    col = np.where(col > 0, col, 1.0)
    R = np.linalg.qr(J_train / col, mode="r")
    Y = solve_triangular(R, (J_test / col).T, trans="T")
    return float(np.sum(Y ** 2))


def cross_validate(cell: Cell, meas: Measurements, k: int = 5, names=None, use_r: bool = True,
                   drift: bool = False, seed: int = 0) -> CrossValidation:
    """k-fold cross-validation of `calib.identify.identify` with the same options. `names`:
    default the arm's set (calib.paramset.resolve: the paper's 31 on the IRB 120, else the set
    chosen from all the measurements), `AUTO` that chosen set; every fold identifies the same set."""
    from calib.drift import campaign_time
    from calib.paramset import resolve

    names = resolve(names, cell.model, meas.q).names

    fold = folds(meas, k, seed)
    t_all = campaign_time(meas.n)
    errors = np.zeros((meas.n, 3))
    train_sq, train_n, weight = 0.0, 0, 0.0
    models = []
    for f in range(k):
        test = fold == f
        train_idx, test_idx = np.flatnonzero(~test), np.flatnonzero(test)
        try:
            res = identify(cell, meas.subset(train_idx), names=names, use_r=use_r, drift=drift)
        except CalibError as exc:
            raise InputError(f"{meas.source}: fold {f + 1} of {k} (identified from {int((~test).sum())} "
                             f"measurements): {exc}; use more measurements or more folds") from None
        held = meas.subset(test_idx)
        r = held.r if use_r else None
        errors[test] = measured_positions(res.model, held.q, r) - cell.ball_centres[held.ball - 1]
        if drift:  # the fold's drift at the held-out measurements' campaign time
            errors[test] += t_all[test, None] * res.drift_mm
        J_train = _design(res.model, meas.q[train_idx], names, campaign_time(train_idx.size) if drift else None)
        J_test = _design(res.model, held.q, names, t_all[test] if drift else None)
        weight += 3 * test_idx.size + leverage(J_train, J_test)
        train_sq += float(np.sum(res.residuals ** 2))
        train_n += res.residuals.shape[0]
        models.append(res.model)
    d2 = np.sum(errors ** 2, axis=1)
    fold_rms = np.array([np.sqrt(d2[fold == f].mean()) for f in range(k)])
    rms = float(np.sqrt(d2.mean()))
    train = float(np.sqrt(train_sq / train_n))
    return CrossValidation(k=k, fold=fold, errors=errors, fold_rms_mm=fold_rms, rms_mm=rms, training_rms_mm=train,
                           model_rms_mm=float(np.sqrt(max(0.0, (rms ** 2 - train ** 2) / 2))),
                           sigma_mm=float(np.sqrt(d2.sum() / weight)), sigma_weight=float(weight),
                           models=tuple(models))


@dataclass(frozen=True)
class AccuracyMap:
    """Covariance-predicted TCP σ (RMS length, mm) at sample configurations of the target
    sphere and the workspace, with their distance (mm) from the balls' centroid."""

    target_distance: np.ndarray
    target_sigma: np.ndarray
    workspace_distance: np.ndarray
    workspace_sigma: np.ndarray
    target_q: np.ndarray | None = None  # (N, 6) deg, the target configurations

    def to_dict(self) -> dict:
        def st(s):
            return {"n": int(s.size), "rms_mm": float(np.sqrt(np.mean(s ** 2))), "max_mm": float(s.max()),
                    "median_mm": float(np.median(s))}
        return {"target": st(self.target_sigma), "workspace": st(self.workspace_sigma)}


def accuracy_map(cell: Cell, result, n_target: int = 200, n_workspace: int = 300, radius_mm: float = 200.0,
                 seed: int = 0) -> AccuracyMap:
    """`calib.identify.predicted_tcp_std` of `result` over seeded configurations in the target
    sphere (radius about the balls' centroid) and anywhere in the workspace."""
    from calib.identify import predicted_tcp_std
    from calib.model import tcp
    from calib.plan import validation_plan

    centre = cell.ball_centroid
    target = validation_plan(cell, n_target, seed=seed, sphere=(centre, radius_mm)).q
    work = validation_plan(cell, n_workspace, seed=seed + 1).q
    dist = lambda q: np.linalg.norm(tcp(cell.model, q) - centre, axis=1)  # noqa: E731
    return AccuracyMap(target_distance=dist(target), target_sigma=predicted_tcp_std(result, target),
                       workspace_distance=dist(work), workspace_sigma=predicted_tcp_std(result, work), target_q=target)


@dataclass(frozen=True)
class TargetEstimate:
    """The estimated RMS TCP error (mm) over target configurations, without a tracker: the
    expectation `rms_mm` and the central `level` interval [low_mm, high_mm] of the realised
    RMS, from the per-coordinate error level `sigma_mm` and the parameter covariance."""

    rms_mm: float
    low_mm: float
    high_mm: float
    level: float
    sigma_mm: float
    effective_dof: float
    n: int
    zero_mm: float = 0.0        # RMS length of the device zero point's type B term

    def to_dict(self) -> dict:
        return {"rms_mm": self.rms_mm, "low_mm": self.low_mm, "high_mm": self.high_mm, "level": self.level,
                "sigma_mm": self.sigma_mm, "zero_uncertainty_mm": self.zero_mm,
                "effective_dof": self.effective_dof, "n": self.n}


def pooled_sigma(*parts) -> float:
    """σ̂ (mm) pooled from hold-out evidence: objects with `sigma_mm` and `sigma_weight`
    (σ̂² = Σ σ_i²·w_i / Σ w_i); parts of weight 0 are skipped."""
    parts = [p for p in parts if p is not None and p.sigma_weight > 0]
    if not parts:
        raise InputError("no hold-out evidence to estimate the error level from")
    return float(np.sqrt(sum(p.sigma_mm ** 2 * p.sigma_weight for p in parts) / sum(p.sigma_weight for p in parts)))


def zero_uncertainty(cell: Cell) -> np.ndarray:
    """(3,) mm: the principal standard uncertainties of the device's zero point in the tool
    frame, for the estimate: `[certificate] zero_uncertainty` on each tool axis when the cell
    gives it, else the zero-setting's (module doc): the calibrator sphere's radius error,
    uniform within ±`[device] calibrator_tolerance`/2 on the three stems alike, which is one
    principal direction (1, 1, 1)/√3 with σ = √3·(tolerance/2)/√3 = tolerance/2."""
    if "zero_uncertainty" in cell.certificate:
        return np.full(3, float(cell.certificate["zero_uncertainty"]))
    tolerance = float(cell.device.get("calibrator_tolerance", DEFAULT_CALIBRATOR_TOLERANCE_MM))
    return np.array([tolerance / 2.0, 0.0, 0.0])


def target_error_estimate(result: IdentificationResult, q_target: np.ndarray, sigma_mm: float,
                          level: float = TARGET_INTERVAL, zero_mm=0.0) -> TargetEstimate:
    """E[RMS²] = trace(M·C) over the configurations `q_target` (N, 6) deg, C the covariance of
    `result` rescaled from its fit's σ to `sigma_mm` (the hold-out σ̂), M = mean J_iᵀJ_i; the
    interval: quantiles of Q = Σ λ_j z_j² over INTERVAL_DRAWS seeded draws (deterministic).
    `zero_mm`: the device zero point's principal standard uncertainties (mm, up to three, e.g.
    `zero_uncertainty(cell)`; a number: that on each tool axis), type B: their squares are more
    eigenvalues. Module docstring for the derivation."""
    if not 0 < level < 1:
        raise InputError(f"interval level must be within (0, 1), got {level!r}")
    q = np.atleast_2d(np.asarray(q_target, dtype=float))
    fit_sigma = float(result.fit.get("sigma_mm", 0.0))
    J = identification_jacobian(result.model, q, result.names, torque_geometry=False)  # (N, 3, P)
    M = np.einsum("nip,niq->pq", J, J) / q.shape[0]
    C = result.covariance * ((sigma_mm / fit_sigma) ** 2 if fit_sigma > 0 else 0.0)
    w, U = np.linalg.eigh((C + C.T) / 2)
    L = U * np.sqrt(np.clip(w, 0.0, None))
    zero = np.asarray(zero_mm, dtype=float).ravel()
    if zero.size > 3 or not np.all(np.isfinite(zero)) or np.any(zero < 0):
        raise InputError(f"zero point uncertainty: expected up to three numbers ≥ 0 mm, got {zero_mm!r}")
    zero = np.full(3, zero[0]) if np.ndim(zero_mm) == 0 else np.concatenate([zero, np.zeros(3 - zero.size)])
    zero_rms = float(np.sqrt(np.sum(zero ** 2)))
    lam = np.concatenate([np.clip(np.linalg.eigvalsh(L.T @ M @ L), 0.0, None), zero ** 2])
    total = float(lam.sum())
    if total <= 0:
        return TargetEstimate(0.0, 0.0, 0.0, level, float(sigma_mm), float("inf"), int(q.shape[0]), zero_rms)
    z2 = np.random.default_rng(0).standard_normal((INTERVAL_DRAWS, lam.size)) ** 2
    lo, hi = (float(v) for v in np.sqrt(np.quantile(z2 @ lam, [(1 - level) / 2, (1 + level) / 2])))
    h = float(total ** 2 / np.sum(lam ** 2))
    return TargetEstimate(rms_mm=float(np.sqrt(total)), low_mm=lo, high_mm=hi, level=level,
                          sigma_mm=float(sigma_mm), effective_dof=h, n=int(q.shape[0]), zero_mm=zero_rms)
