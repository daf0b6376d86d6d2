"""The motions the shipped RAPID modules command, sampled along the controller's path, and
their swept clearance (docs/conventions.md §11).

`MoveAbsJ`/`MoveJ` interpolate the joints linearly; `MoveL` moves the TCP on a straight line
with the orientation interpolated (slerp), joints by IK at every sample. Samples are dense
enough that no point of any body moves more than `step_mm` (1 mm) between two of them: for
joint moves from a bound ρ_j on every body point's distance to axis j (the chain's lengths
plus the capsule ends and radii), for linear moves by subdividing until the joint bound holds.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from calib.collision import Scene, clearances
from calib.ik import solve_batch
from calib.model import fk

MODULES = Path(__file__).resolve().parent.parent / "rapid" / "modules"


def _pers(name: str, default: float) -> float:
    """A PERS num of the shipped TriCal.mod (trRetract …), so the model follows the module."""
    try:
        text = (MODULES / "TriCal.mod").read_text(encoding="utf-8")
    except OSError:
        return default
    m = re.search(rf"PERS\s+num\s+{name}\s*:=\s*([-+0-9.Ee]+)\s*;", text)
    return float(m.group(1)) if m else default


#: TriCal.mod's trRetract: the retract point is this far along the device body, mm.
RETRACT_MM = _pers("trRetract", 15.0)
#: TriCal.mod's trMaxVia: the most via-points the controller follows into one configuration
#: (more stop the campaign there, next to a ball).
MAX_VIA = int(_pers("trMaxVia", 20))


@dataclass(frozen=True, eq=False)
class Move:
    """One commanded motion: what it is (`kind`, e.g. "approach", "retract", "transfer"), the
    plan row it belongs to (`config`), the instruction ("MoveAbsJ", "MoveL", "MoveJ") and its
    joint samples q (S, 6) deg, start and end included. `contact` (S,) is the ball the contact
    zone may touch at each sample (0: none), or None to derive it from the approach `corridors`
    and their `radius` (`contact_along`) when the move is checked."""

    kind: str
    config: int
    instruction: str
    q: np.ndarray
    contact: np.ndarray | None = None  # None: from `corridors` (see contact_along), when checked
    corridors: tuple = ()
    radius: float = 0.0


def reach_bounds(scene: Scene) -> np.ndarray:
    """ρ_j (6,) mm: no body point is farther than this from joint j's origin in any pose."""
    m = scene.model
    step = np.hypot(m.a, m.d)  # |o_{i+1} − o_i| for i = 1..5 (row i+1 of the MDH table)
    caps = scene.moving
    ext = np.maximum(np.linalg.norm(caps.a, axis=1), np.linalg.norm(caps.b, axis=1)) + caps.radius
    rho = np.zeros(6)
    for j in range(1, 7):
        best = 0.0
        for k in range(len(caps)):
            f = int(caps.frame[k])
            if f < j:
                continue
            best = max(best, float(step[j:f].sum() + ext[k]))
        rho[j - 1] = best
    return rho


def joint_samples(q0: np.ndarray, q1: np.ndarray, rho: np.ndarray, step_mm: float = 1.0) -> np.ndarray:
    """Samples (S, 6) of the joint-interpolated move q0 → q1 (deg), start and end included."""
    bound = float(np.sum(np.radians(np.abs(np.asarray(q1) - q0)) * rho))
    n = max(1, int(math.ceil(bound / step_mm)))
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    return q0 + t * (np.asarray(q1) - q0)


def _slerp(R0: np.ndarray, R1: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Rotations (T, 3, 3) from R0 to R1 at fractions t (T,) along the shortest arc."""
    from calib.plan import axis_angle

    Rr = R0.T @ R1
    angle = math.acos(max(-1.0, min(1.0, (np.trace(Rr) - 1) / 2)))
    if angle < 1e-12:
        return np.broadcast_to(R0, (len(t), 3, 3)).copy()
    axis = np.array([Rr[2, 1] - Rr[1, 2], Rr[0, 2] - Rr[2, 0], Rr[1, 0] - Rr[0, 1]])
    if np.linalg.norm(axis) < 1e-9:  # 180°: any axis of the symmetric part
        w, v = np.linalg.eigh(Rr + Rr.T)
        axis = v[:, -1]
    return R0 @ axis_angle(np.broadcast_to(axis, (len(t), 3)), angle * t)


def linear_samples(scene: Scene, q0: np.ndarray, T1: np.ndarray, rho: np.ndarray,
                   step_mm: float = 1.0, max_rounds: int = 6) -> list[tuple[np.ndarray, bool]]:
    """Samples of MoveL moves from joints q0 (M, 6) to tool poses T1 (M, 4, 4) in {W}: per move
    (q (S, 6), ok); ok False if a sample has no IK solution on the start's branch (a MoveL keeps
    its configuration) within the limits. One IK batch per refinement round for all moves."""
    q0 = np.atleast_2d(q0)
    T1 = np.asarray(T1).reshape(-1, 4, 4)
    T0 = fk(scene.model, q0)
    ts = [np.linspace(0.0, 1.0, 9) for _ in range(len(q0))]
    out: list = [None] * len(q0)
    todo = list(range(len(q0)))
    for _ in range(max_rounds):
        if not todo:
            break
        Ts, seeds, spans, at = [], [], [], 0
        for m in todo:
            t = ts[m]
            T = np.zeros((len(t), 4, 4))
            same = np.abs(T0[m, :3, :3] - T1[m, :3, :3]).max() < 1e-12  # a pure translation
            T[:, :3, :3] = T0[m, :3, :3] if same else _slerp(T0[m, :3, :3], T1[m, :3, :3], t)
            T[:, :3, 3] = T0[m, :3, 3] + t[:, None] * (T1[m, :3, 3] - T0[m, :3, 3])
            T[:, 3, 3] = 1.0
            spans.append((at, len(t)))
            at += len(t)
            Ts.append(T)
            seeds.append(np.broadcast_to(q0[m], (len(t), 6)))
        q_all, ok_all = solve_batch(scene.model, np.concatenate(Ts), np.concatenate(seeds))
        again = []
        for m, (s0, n) in zip(todo, spans):
            q, ok = q_all[s0:s0 + n], bool(ok_all[s0:s0 + n].all())
            bounds = np.sum(np.radians(np.abs(np.diff(q, axis=0))) * rho, axis=1)
            out[m] = (q, ok)
            if ok and np.any(bounds > step_mm):
                ts[m] = np.unique(np.concatenate([ts[m], _subdivide(ts[m], bounds, step_mm)]))
                again.append(m)
        todo = again
    return out


def _subdivide(t: np.ndarray, bounds: np.ndarray, step_mm: float) -> np.ndarray:
    """The inner points of every stretch t[i]..t[i+1] whose bound exceeds step_mm, cut into
    ceil(bound / step_mm) equal parts (what np.linspace gives, for all stretches at once)."""
    i = np.flatnonzero(bounds > step_mm)
    n = np.ceil(bounds[i] / step_mm).astype(int)
    rep = np.repeat(np.arange(len(i)), n - 1)
    j = np.arange(len(rep)) - np.repeat(np.cumsum(n - 1) - (n - 1), n - 1) + 1
    return j * ((t[i + 1] - t[i]) / n)[rep] + t[i][rep]


def contact_along(scene: Scene, q: np.ndarray, corridors: list[tuple], radius: float,
                  p: np.ndarray | None = None, R: np.ndarray | None = None) -> np.ndarray:
    """Per sample, the ball (1..N) whose approach corridor holds the TCP, else 0. A corridor is
    (ball, centre (3,), top (3,)[, body (3,) in the tool frame]): the segment from the ball
    centre up the device axis of the planned pose; the TCP is in it when within `radius` (the
    probe's max step) of that segment and, with `body`, also within `radius` of the half-line
    from the centre up the device's *current* body axis. A joint move turns the device on its
    way down, and the contact zone is exempt only where both hold: where the TCP comes in from
    the side on a turned device, the tips are checked (an independent check that follows the
    current axis saw 7.8 mm where the planned segment alone exempted them). p (S, 3), R (S, 3, 3):
    the TCP's position and orientation in {W} at q, if known."""
    from calib.collision import point_segment

    out = np.zeros(len(q), dtype=int)
    if not corridors:
        return out
    if p is None or (R is None and any(len(c) > 3 for c in corridors)):
        T = fk(scene.model, q)
        p, R = T[:, :3, 3], T[:, :3, :3]
    for cor in corridors:
        ball, c, top = cor[:3]
        inside = (point_segment(p, c, top) <= radius) & (out == 0)
        if len(cor) > 3:
            inside &= _on_axis(p, R, c, cor[3], radius)
        out[inside] = ball
    return out


def _on_axis(p: np.ndarray, R: np.ndarray, c: np.ndarray, body_tool: np.ndarray, radius: float) -> np.ndarray:
    """(S,) bool: the points p are within `radius` of the half-line from c along R·body_tool
    (not more than `radius` below c); c and body_tool (3,) or one per point (S, 3)."""
    w = np.einsum("sij,sj->si", R, np.broadcast_to(body_tool, p.shape))
    rel = p - c
    s = np.einsum("si,si->s", rel, w)
    return (np.linalg.norm(rel - s[:, None] * w, axis=1) <= radius) & (s >= -radius)


def corridor_radius(scene: Scene, radius: float) -> float:
    """The contact corridor's radius (mm) a check uses: `radius` (the probe's max step), less the
    geometry's `model_margin` on a planner's scene (calib.collision.planning_scene). Near the
    corridor's edge the tips' clearance to the ball falls ≈5 mm per mm of sideways offset, and
    the robot that runs is off the planner's model by tenths of a mm to ~1 mm: the planner
    excuses the tips only where the real robot is still inside the corridor."""
    g = scene.geometry
    return max(radius - g.model_margin, 0.0) if g.planning else radius


@dataclass(frozen=True)
class MoveCheck:
    """The smallest clearance of a move (mm), where (sample index, fraction of the move) and
    between which two bodies."""

    kind: str
    config: int
    instruction: str
    clearance: float
    sample: int
    fraction: float
    bodies: tuple[str, str]
    q: np.ndarray  # joints at the closest approach


def check_moves(scene: Scene, moves: list[Move], coarse: int = 12) -> list[MoveCheck]:
    """The swept clearance of every move (all pairs, on the 1 mm sampling).

    Evaluated at every `coarse`-th sample first. A capsule is fixed by its two ends, so a pair's
    distance changes by at most the two capsules' end displacements; between two evaluated
    samples that is bounded by the largest chord of any capsule end over the stretch (×1.2
    for the arc, +0.1 mm), doubled for pairs of moving bodies. A stretch is evaluated sample by
    sample only where this bound lets it fall below the clearance, or where the contact
    exemption switches inside it. Hence a move reported clear keeps the clearance at every
    sample; a violating move's reported minimum is the worst evaluated sample."""
    if not moves:
        return []
    names = scene.pair_names
    need = scene.geometry.clearance
    Q = np.concatenate([m.q for m in moves])
    lazy = [m.contact is None and bool(m.corridors) for m in moves]
    T = fk(scene.model, np.concatenate([m.q for m, z in zip(moves, lazy) if z])) if any(lazy) else None
    CB, at = [], 0
    for m, z in zip(moves, lazy):
        if z:
            n = len(m.q)
            CB.append(contact_along(scene, m.q, list(m.corridors), corridor_radius(scene, m.radius),
                                    T[at:at + n, :3, 3], T[at:at + n, :3, :3]))
            at += len(m.q)
        else:  # no corridor: nothing may touch
            CB.append(m.contact if m.contact is not None else np.zeros(len(m.q), dtype=int))
    CB = np.concatenate(CB)
    starts = np.cumsum([0] + [len(m.q) for m in moves])
    picks = np.unique(np.concatenate([np.arange(s, e, coarse).tolist() + [e - 1] for s, e in zip(starts[:-1], starts[1:])]))
    value = np.full(len(Q), np.inf)
    pair = np.zeros(len(Q), dtype=int)
    c = clearances(scene, Q[picks], CB[picks])
    value[picks], pair[picks] = c.min, c.pair
    lo, hi = picks[:-1], picks[1:]
    chord = np.maximum(np.linalg.norm(np.diff(c.a, axis=0), axis=-1),
                       np.linalg.norm(np.diff(c.b, axis=0), axis=-1)).max(axis=1)  # (picks-1,)
    moved = 2.0 * (1.2 * chord + 0.1)
    same = np.searchsorted(starts, lo, side="right") == np.searchsorted(starts, hi, side="right")
    changes = np.concatenate([[0], np.cumsum(CB[1:] != CB[:-1])])
    switch = changes[hi] != changes[lo]
    low = np.minimum(value[lo], value[hi])
    hidden = (low >= need) & ((value[lo] + value[hi]) / 2 - moved / 2 < need)
    refine = [np.arange(a + 1, b) for a, b, h, sw, sm in zip(lo, hi, hidden, switch, same)
              if sm and b - a > 1 and (h or sw)]
    if refine:
        r = np.concatenate(refine)
        c = clearances(scene, Q[r], CB[r])
        value[r], pair[r] = c.min, c.pair
    out = []
    for m, (s, e) in zip(moves, zip(starts[:-1], starts[1:])):
        k = s + int(np.argmin(value[s:e]))
        n = e - s
        out.append(MoveCheck(m.kind, m.config, m.instruction, float(value[k]), k - s,
                             (k - s) / max(n - 1, 1), names[pair[k]], Q[k].copy()))
    return out
