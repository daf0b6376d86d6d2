"""Observability-optimal calibration plans: a candidate pool and an exchange selection.

1. `candidate_pool`: reachable probe configurations at the balls — nominal TCP on a ball
   centre, the device's body direction uniform in the cone about +z of {W}, uniform spin, and
   for each pose one IK branch drawn at random among those that pass the feasibility filter
   (so the pool spreads over every robconf that reaches). The filter is pluggable: any
   function `(cell, ball (N,), q (N, 6) deg) -> (keep (N,) bool, reasons (N,) str)`; the
   default (`limits_filter`) keeps configurations inside the joint limits by a margin and
   away from singularities (`calib.plan.admissible`).
2. `select`: n of the pool's candidates by an exchange algorithm (DETMAX style: add the best
   candidate, drop the worst of the n + 1, until the design stops changing) with rank-3
   updates of the information matrix's inverse (each measurement is a 3-row block):
   - `d-optimal`: maximise log det(JᵀJ) of the column-scaled Jacobian;
   - `target`: minimise the mean predicted TCP variance over a dense sample of the target
     sphere (I-optimality, trace(W M⁻¹)), then a few reweighting rounds that give the worst
     target points more weight (towards the max); of these designs and the d-optimal one
     (the start), the one with the smallest expected maximum error wins (`expected_max`: the
     median over 200 parameter-error draws from the predicted covariance and over the sample's
     sets of 100, the validation's size, of the largest error in the set);
   - `random`: n distinct candidates at random.
   Seeded and reproducible.

    >>> from calib.cell import default_cell
    >>> cell = default_cell()
    >>> pool = candidate_pool(cell, 300, seed=1)
    >>> len(pool), sorted(set(pool.ball.tolist()))
    (300, [1, 2, 3])
    >>> plan = select_plan(cell, pool, 36, "d-optimal", seed=1)
    >>> len(plan), plan.kind
    (36, 'calibration')
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from calib.cell import Cell
from calib.errors import InputError
from calib.ik import flange_solutions, robconf, world_to_flange
from calib.observability import blocks, column_scale, target_configurations
from calib.plan import (
    DEFAULT_BODY_DIRECTION,
    DEFAULT_CONE_DEG,
    DEFAULT_PLAN_SETTINGS,
    Plan,
    PlanError,
    PlanSettings,
    _check_cone,
    _check_seed,
    _setting,
    _unit,
    admissible,
    oriented_poses,
    random_cone,
)

SELECTIONS = ("random", "d-optimal", "target")
DEFAULT_POOL = 2000
#: Candidates per selected configuration in a default pool smaller than DEFAULT_POOL.
POOL_PER_SELECTED = 45


def default_pool_size(n: int) -> int:
    """The default pool for selecting n: DEFAULT_POOL, or 45 candidates per selected
    configuration where that is fewer (at least 300), so that small plans stay quick."""
    return int(min(DEFAULT_POOL, max(300, POOL_PER_SELECTED * int(n))))

#: (cell, ball (N,), q (N, 6) deg) -> (keep (N,) bool, reason (N,) str, "" where kept).
FeasibilityFilter = Callable[[Cell, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


def limits_filter(cell: Cell, ball: np.ndarray, q: np.ndarray,
                  settings: PlanSettings = DEFAULT_PLAN_SETTINGS) -> tuple[np.ndarray, np.ndarray]:
    """Joint limits by the margin and singularity distances of `calib.plan.admissible`."""
    ok = admissible(cell.model, q, settings)
    return ok, np.where(ok, "", "joint limits or singularity")


def combine_filters(*filters: FeasibilityFilter) -> FeasibilityFilter:
    """One filter keeping what all keep; each filter sees only the rows the earlier ones kept
    (put the cheap ones first); the reason is the first filter's that refused."""
    def combined(cell, ball, q):
        keep = np.ones(len(ball), dtype=bool)
        reason = np.full(len(ball), "", dtype=object)
        for f in filters:
            idx = np.flatnonzero(keep)
            if idx.size == 0:
                break
            k, r = f(cell, ball[idx], q[idx])
            k = np.asarray(k, dtype=bool)
            reason[idx[~k]] = np.asarray(r, dtype=object)[~k]
            keep[idx[~k]] = False
        return keep, reason
    return combined


def pose_clearance_filter(scene) -> FeasibilityFilter:
    """Collision filter of the pose alone (calib.safeplan.static_ok): cheap, for the pool."""
    from calib.safeplan import static_ok

    def check(cell, ball, q):
        ok = static_ok(scene, q, ball)
        return ok, np.where(ok, "", "collision at the probe pose")
    return check


def screen_filter(scene, max_step: float) -> FeasibilityFilter:
    """Collision screen for the pool (calib.safeplan.rows_screen): the probe pose, the lift
    point and the extreme probing corrections' end poses, statically. Cheap, and refuses
    most of what `clearance_filter` would, so that the selection rarely picks a candidate the
    final check throws out."""
    from calib.safeplan import rows_screen

    def check(cell, ball, q):
        ok = rows_screen(scene, q, ball, max_step)
        return ok, np.where(ok, "", "collision at the probe pose, lift point or a probing correction's end")
    return check


def retract_filter(cell: Cell, ball: np.ndarray, q: np.ndarray,
                   settings: PlanSettings = DEFAULT_PLAN_SETTINGS) -> tuple[np.ndarray, np.ndarray]:
    """The controller finds the retract point inside the limits by the margin (calib.retract,
    as TriCal.mod's trRetractJoints; else the campaign stops with ERR_ROBLIMIT)."""
    from calib.retract import retract_ok

    ok = retract_ok(cell.model, q, settings.limit_margin_deg)
    return ok, np.where(ok, "", "no retract point within the joint limits")


def clearance_filter(scene, max_step: float) -> FeasibilityFilter:
    """Collision filter (calib.safeplan.rows_ok on a calib.collision Scene): the probe pose,
    approach, probing corrections, retract and the way up to the lift point keep the cell's
    clearance (docs/conventions.md §11)."""
    from calib.safeplan import rows_ok

    def check(cell, ball, q):
        ok = rows_ok(scene, q, ball, max_step)
        return ok, np.where(ok, "", "collision (pose or moves)")
    return check


@dataclass(frozen=True, eq=False)
class CandidatePool:
    """Candidates: ball (N,), joints q (N, 6) deg, target poses T_world_tool (N, 4, 4),
    robconf (N, 4); `rejected` counts the filtered-out IK branches by reason."""

    ball: np.ndarray
    q: np.ndarray
    T_world_tool: np.ndarray
    conf: np.ndarray
    rejected: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.ball.shape[0])


def _wrap_into_limits(q: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """Axes 4 and 6 wrapped into [−180, 180) deg (the limits filter then judges them; NaN rows kept)."""
    q = q.copy()
    for j in (3, 5):
        q[..., j] = (q[..., j] + 180.0) % 360.0 - 180.0
    return q


def candidate_pool(cell: Cell, n: int = DEFAULT_POOL, seed: int = 0, cone_deg: float | None = None,
                   body_direction: Sequence[float] | None = None, feasibility: FeasibilityFilter | None = None,
                   balls: Sequence[int] | None = None, max_rounds: int = 50) -> CandidatePool:
    """n candidate probe configurations, an equal share (±1) on each ball; see the module doc.
    Raises PlanError when the cone/filter leave too few in `max_rounds` rounds."""
    n = int(n)
    if n < 1:
        raise InputError(f"--pool must be at least 1, got {n}")
    seed = _check_seed(int(seed))
    cone_deg = _check_cone(_setting(cell, "cone", cone_deg, DEFAULT_CONE_DEG))
    body = _unit(_setting(cell, "body_direction", body_direction, DEFAULT_BODY_DIRECTION))
    feasibility = feasibility or limits_filter
    model = cell.model
    centres = cell.ball_centres
    ball_ids = list(range(1, len(centres) + 1)) if balls is None else [int(b) for b in balls]
    rng = np.random.default_rng(seed)
    share = [n // len(ball_ids) + (1 if k < n % len(ball_ids) else 0) for k in range(len(ball_ids))]
    rejected: dict[str, int] = {}
    out_b, out_q, out_T = [], [], []
    for b, want in zip(ball_ids, share):
        got_q, got_T = [], []
        batch = max(64, want)
        for _ in range(max_rounds):
            if len(got_q) >= want:
                break
            w = random_cone(rng, batch, np.array([0.0, 0.0, 1.0]), cone_deg)
            T = oriented_poses(rng, np.broadcast_to(centres[b - 1], (batch, 3)), body, w)
            sols = _wrap_into_limits(flange_solutions(model, world_to_flange(model, T)), model.joint_limits)
            flat = sols.reshape(-1, 6)
            exists = ~np.isnan(flat[:, 0])
            keep = np.zeros(flat.shape[0], dtype=bool)
            if exists.any():
                k, why = feasibility(cell, np.full(int(exists.sum()), b), flat[exists])
                keep[exists] = k
                for r in np.asarray(why, dtype=object)[~np.asarray(k)]:
                    rejected[str(r)] = rejected.get(str(r), 0) + 1
            keep = keep.reshape(batch, 8)
            # One feasible branch per pose, at random: spread over the robconfs that reach.
            score = np.where(keep, rng.uniform(size=keep.shape), -1.0)
            pick = np.argmax(score, axis=1)
            has = keep.any(axis=1)
            got_q.extend(sols[np.arange(batch), pick][has])
            got_T.extend(T[has])
        if len(got_q) < want:
            raise PlanError(f"ball {b}: only {len(got_q)} feasible candidates found in {max_rounds * batch} "
                            f"poses (cone {cone_deg:g} deg)")
        out_b += [b] * want
        out_q += got_q[:want]
        out_T += got_T[:want]
    q = np.array(out_q)
    return CandidatePool(ball=np.array(out_b), q=q, T_world_tool=np.array(out_T), conf=robconf(model, q),
                         rejected=rejected)


# -- exchange -------------------------------------------------------------------
def _inv(M: np.ndarray) -> np.ndarray:
    ridge = 1e-10 * np.trace(M) / M.shape[0]
    return np.linalg.inv(M + ridge * np.eye(M.shape[0]))


def _gains(A: np.ndarray, M_inv: np.ndarray, W: np.ndarray | None, sign: float) -> np.ndarray:
    """Criterion change for adding (sign +1) or removing (−1) each block A (N, 3, P).

    D: log det change, ±log det(I ± A M⁻¹ Aᵀ) (larger is better for adding; for removing,
    the loss). I (W given): the decrease of trace(W M⁻¹) when adding,
    trace((I + G)⁻¹ A H Aᵀ) with H = M⁻¹ W M⁻¹; its increase when removing."""
    AM = A @ M_inv  # (N, 3, P)
    G = AM @ np.swapaxes(A, 1, 2)
    I3 = np.eye(3)
    S = I3 + sign * G
    if W is None:
        sgn, ld = np.linalg.slogdet(S)
        return np.where(sgn > 0, sign * ld, np.inf if sign < 0 else -np.inf)
    H = M_inv @ W @ M_inv
    K = (A @ H) @ np.swapaxes(A, 1, 2)
    try:
        X = np.linalg.solve(S, K)
    except np.linalg.LinAlgError:
        X = np.einsum("nij,njk->nik", np.linalg.pinv(S), K)
    return np.einsum("nii->n", X)


def _update(M_inv: np.ndarray, a: np.ndarray, sign: float) -> np.ndarray:
    """(M ± aᵀa)⁻¹ from M⁻¹ (Woodbury, a (3, P))."""
    aM = a @ M_inv
    S = np.eye(3) + sign * aM @ a.T
    return M_inv - sign * aM.T @ np.linalg.solve(S, aM)


def exchange(A: np.ndarray, n: int, W: np.ndarray | None = None, start: np.ndarray | None = None,
             rng: np.random.Generator | None = None, max_steps: int | None = None) -> np.ndarray:
    """Indices (n,) into the candidate blocks A (N, 3, P) (column-scaled) chosen by exchange:
    repeatedly add the candidate that improves the criterion most, then remove the selected one
    whose removal costs least, until the added one is the one removed. Criterion: D-optimal
    (W None) or I-optimal, trace(W M⁻¹) (W (P, P) symmetric)."""
    N = A.shape[0]
    if not 1 <= n <= N:
        raise InputError(f"cannot select {n} of {N} candidates")
    rng = rng or np.random.default_rng(0)
    sel = np.array(start if start is not None else rng.choice(N, n, replace=False))
    inside = np.zeros(N, dtype=bool)
    inside[sel] = True
    M = np.einsum("nip,niq->pq", A[sel], A[sel])
    M_inv = _inv(M)
    max_steps = max_steps or 20 * n
    for step in range(max_steps):
        g = _gains(A, M_inv, W, +1.0)
        g[inside] = -np.inf
        j = int(np.argmax(g))
        M_inv = _update(M_inv, A[j], +1.0)
        inside[j] = True
        cand = np.flatnonzero(inside)
        loss = _gains(A[cand], M_inv, W, -1.0)
        i = int(cand[np.argmin(loss)])
        inside[i] = False
        if i == j:
            M_inv = _update(M_inv, A[j], -1.0)
            break
        M_inv = _update(M_inv, A[i], -1.0)
        if step % 25 == 24:  # refresh against round-off
            Si = A[inside]
            M_inv = _inv(np.einsum("nip,niq->pq", Si, Si))
    return np.flatnonzero(inside)


#: Target configurations per set in the score: the validation's target set (`trical simulate`
#: and `trical demo` judge the max over 100); the max over all 400 of the sample is ruled by
#: its few most extreme points and picks plans that fit those (issue 11).
SCORE_SET = 100
#: Exponent of the reweighting rounds' update (weights × (variance / mean)^power).
REWEIGHT_POWER = 1.0


def expected_max(B: np.ndarray, L: np.ndarray, draws: np.ndarray, set_size: int = SCORE_SET) -> float:
    """The expected 'max after calibration' (up to the factor σ) of a design with M⁻¹ = L·Lᵀ
    (column-scaled units), for target blocks B (T, 3, P): the median, over parameter-error
    draws δp = L·z (z rows of `draws` (D, P)) and over the T // set_size consecutive sets of
    `set_size` target configurations (one set of all T when T < set_size), of the largest TCP
    error |B·δp| in the set."""
    T, _, P = B.shape
    e = np.sqrt(np.sum((B.reshape(-1, P) @ (L @ draws.T)).reshape(T, 3, -1) ** 2, axis=1))  # (T, D)
    m = min(int(set_size), T)
    k = T // m
    return float(np.median(e[:k * m].reshape(k, m, -1).max(axis=1)))


def select_indices(cell: Cell, pool: CandidatePool, n: int, criterion: str = "target", seed: int = 0,
                   names: Sequence[str] | str | None = None, n_target: int = 400,
                   reweight_rounds: int = 3, target_q: np.ndarray | None = None) -> np.ndarray:
    """Indices (n,) into the pool for the criterion (`SELECTIONS`); see the module doc.
    `names` None: the arm's default set (calib.paramset.resolve, chosen on the pool)."""
    from calib.paramset import resolve

    if criterion not in SELECTIONS:
        raise InputError(f"--select: unknown criterion {criterion!r} (choose from {', '.join(SELECTIONS)})")
    n = int(n)
    if not 1 <= n <= len(pool):
        raise InputError(f"cannot select {n} configurations from a pool of {len(pool)} (--pool)")
    if criterion != "random":
        names = resolve(names, cell.model, pool.q).names
    P = len(names or ())
    if 3 * n <= P and criterion != "random":
        raise InputError(f"{P} parameters need at least {P // 3 + 1} measurements; asked for {n}")
    rng = np.random.default_rng(_check_seed(int(seed)))
    if criterion == "random":
        return np.sort(rng.choice(len(pool), n, replace=False))
    A = blocks(cell, pool.q, names)
    scale = column_scale(A)
    A = A / scale
    sel = exchange(A, n, None, rng=rng)  # D-optimal: also the start of the target search
    if criterion == "d-optimal":
        return sel
    tq = target_configurations(cell, n_target, seed=int(rng.integers(2**31))) if target_q is None else target_q
    B = blocks(cell, tq, names) / scale
    Bf = B.reshape(-1, P)

    def variances(sel):
        M_inv = _inv(np.einsum("nip,niq->pq", A[sel], A[sel]))
        return np.sum((Bf @ M_inv) * Bf, axis=1).reshape(B.shape[0], 3).sum(axis=1)

    draws = rng.standard_normal((200, P))

    def score(sel):
        M = np.einsum("nip,niq->pq", A[sel], A[sel])
        return expected_max(B, np.linalg.cholesky(_inv(M)), draws, SCORE_SET)

    best, best_score = sel, score(sel)
    w = np.full(B.shape[0], 1.0 / B.shape[0])
    for _ in range(1 + max(0, int(reweight_rounds))):
        W = (Bf * np.repeat(w, 3)[:, None]).T @ Bf
        sel = exchange(A, n, W, start=sel, rng=rng)
        sc = score(sel)
        if sc < best_score:
            best, best_score = sel, sc
        v = variances(sel)
        w = w * (v / v.mean()) ** REWEIGHT_POWER  # towards the worst points (minimax)
        w /= w.sum()
    return best


def order_for_travel(pool: CandidatePool, idx: np.ndarray) -> np.ndarray:
    """idx reordered: grouped by ball (ascending), within a ball a nearest-neighbour tour in
    joint space (largest joint move, deg) starting from the configuration nearest zero."""
    out = []
    for b in sorted(set(pool.ball[idx].tolist())):
        rest = [int(i) for i in idx if pool.ball[i] == b]
        cur = min(rest, key=lambda i: float(np.max(np.abs(pool.q[i]))))
        tour = [cur]
        rest.remove(cur)
        while rest:
            cur = min(rest, key=lambda i: float(np.max(np.abs(pool.q[i] - pool.q[tour[-1]]))))
            tour.append(cur)
            rest.remove(cur)
        out += tour
    return np.array(out, dtype=int)


def plan_from_pool(pool: CandidatePool, idx: np.ndarray) -> Plan:
    """A calibration Plan of the pool's candidates idx (in that order), configs 1..n."""
    idx = np.asarray(idx, dtype=int)
    return Plan(config=np.arange(1, idx.size + 1), ball=pool.ball[idx].copy(), q=pool.q[idx].copy(),
                T_world_tool=pool.T_world_tool[idx].copy())


def subpool(pool: CandidatePool, keep: np.ndarray) -> CandidatePool:
    """The candidates where `keep` (bool mask or indices)."""
    return CandidatePool(ball=pool.ball[keep], q=pool.q[keep], T_world_tool=pool.T_world_tool[keep],
                         conf=pool.conf[keep], rejected=dict(pool.rejected))


def select_plan(cell: Cell, pool: CandidatePool, n: int, criterion: str = "target", seed: int = 0,
                names: Sequence[str] | str | None = None, n_target: int = 400,
                final_check: FeasibilityFilter | None = None, max_rounds: int = 6) -> Plan:
    """n configurations of the pool selected by `criterion`, ordered for travel.

    `final_check` (an expensive filter, e.g. `clearance_filter` with the swept moves) is run
    on the selected candidates only: those it refuses leave the pool and the selection is
    repeated (at most `max_rounds` times), so the plan never holds a refused candidate."""
    alive = np.ones(len(pool), dtype=bool)
    checked = np.zeros(len(pool), dtype=bool)
    for _ in range(max(1, max_rounds)):
        where = np.flatnonzero(alive)
        idx = where[select_indices(cell, subpool(pool, where), n, criterion, seed, names, n_target)]
        if final_check is None:
            return plan_from_pool(pool, order_for_travel(pool, idx))
        todo = idx[~checked[idx]]
        if todo.size:
            ok, _ = final_check(cell, pool.ball[todo], pool.q[todo])
            checked[todo] = True
            alive[todo[~np.asarray(ok, dtype=bool)]] = False
        if alive[idx].all():
            return plan_from_pool(pool, order_for_travel(pool, idx))
    raise PlanError(f"the final check kept refusing selected candidates after {max_rounds} rounds "
                    f"({int((~alive).sum())} refused); try a larger --pool or a smaller cone")
