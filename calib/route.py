"""The campaign's motions, safe routes between configurations and their order (docs/conventions.md §11).

Per calibration configuration TriCal.mod commands: the move into it (through the plan's joint
via-points, MoveAbsJ), MoveAbsJ to its retract point (trRetract mm up the device body),
MoveAbsJ onto the ball, the probing corrections (MoveL, each at most `max_step`), MoveL back
to the retract point. A safe route leaves a ball up the device axis to the *knee*, where the
contact zone has cleared the ball, then straight up in {W} to `safe_height` above the ball
(the *lift point*), crosses to the next lift point, raised through joint via-points where the
direct joint move is not clear, and comes down through the next knee.
Validation rows (ball 0) are reached by MoveAbsJ from the previous row, through via-points.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from calib.collision import Scene
from calib.ik import solve_batch
from calib.model import fk
from calib.motion import RETRACT_MM, Move, MoveCheck, check_moves, joint_samples, linear_samples, reach_bounds
from rapid.kinematics import IRB120_JOINT_SPEEDS

#: IRB 120 maximum axis speeds, deg/s (ABB product specification, axes 1–6; home: rapid.kinematics).
IRB120_MAX_SPEED_DEG_S = np.array(IRB120_JOINT_SPEEDS)
#: TriCal.mod's trTravelSpeed / trProbeSpeed: TCP mm/s.
TRAVEL_SPEED_MM_S = 200.0
PROBE_SPEED_MM_S = 10.0
#: Raises tried for via-points: offsets of axes 2 and 3, deg (arm back and forearm up).
RAISES_DEG = [(-10.0, -10.0), (-20.0, -20.0), (0.0, -30.0), (-30.0, -30.0), (-20.0, -45.0),
              (-40.0, -40.0), (0.0, -60.0), (-45.0, -60.0)]


@dataclass(frozen=True, eq=False)
class Campaign:
    """A plan with its route: rows in order (config, ball, q (N, 6) deg) and the joint
    via-points of the move into each row (list of (k, 6) arrays)."""

    config: np.ndarray
    ball: np.ndarray
    q: np.ndarray
    via: list[np.ndarray] = field(default_factory=list)


def body_world(scene: Scene, T: np.ndarray, body_tool: np.ndarray | None = None) -> np.ndarray:
    """The device's body direction (N, 3) in {W} at tool poses T (N, 4, 4)."""
    b = -np.ones(3) / math.sqrt(3.0) if body_tool is None else np.asarray(body_tool, float)
    return T[:, :3, :3] @ (b / np.linalg.norm(b))


def lift_distance(scene: Scene, w: np.ndarray, ball_z: float = 0.0) -> np.ndarray:
    """How far up the body (N,) mm the TCP would go to reach `safe_height` above the ball plane."""
    h = scene.geometry.safe_height
    return np.maximum(RETRACT_MM, (h - ball_z) / np.maximum(w[:, 2], 0.2))


def knee_distance(scene: Scene, body_tool: np.ndarray | None = None) -> float:
    """How far up the body (mm) the TCP goes before the way up turns straight up in {W}: the
    first distance (in 0.5 mm steps, at least RETRACT_MM) from which on the contact zone stays
    `[geometry] clearance` + `model_margin` + 1 mm from a ball at the probe pose's TCP. Up to
    there the contact zone may touch its ball (the approach corridor); beyond it nothing may.
    The same on the plain and the planner's scene (the corridor must be the same in both)."""
    from calib.collision import point_segment
    from calib.model import tool_pose

    g = scene.geometry
    need = g.clearance + (0.0 if g.planning else g.model_margin) + 1.0
    T6 = tool_pose(scene.model)
    b = T6[:3, :3] @ (-np.ones(3) / math.sqrt(3.0) if body_tool is None else np.asarray(body_tool, float))
    b = b / np.linalg.norm(b)
    k = scene.contact
    caps = scene.moving
    d = np.arange(RETRACT_MM, RETRACT_MM + 500.0, 0.5)
    centre = T6[:3, 3] - d[:, None] * b  # the ball's centre in {6} with the TCP d up the body
    gap = point_segment(centre, caps.a[k], caps.b[k]) - caps.radius[k] - float(np.max(scene.world.sphere_r))
    short = np.flatnonzero(gap < need)
    return float(d[0] if not len(short) else d[min(short[-1] + 1, len(d) - 1)])


@dataclass(frozen=True)
class Stops:
    """Per row: retract, lift and knee joints (N, 6), the corridors (ball, centre, top, body
    direction in the tool frame; calib.motion.contact_along) and ok. The way up from the retract
    point is the joint moves through `up(k)`: the knee (the TCP `knee_distance` up the body),
    then the lift point straight above it; the way down is the reverse, `down(k)`."""

    retract: np.ndarray
    lift: np.ndarray
    corridor: list
    ok: np.ndarray
    knee: np.ndarray

    def up(self, k: int) -> list[np.ndarray]:
        """Joint points (after the retract point) of row k's way up: the knee, the lift point
        (only the lift point where the two coincide)."""
        if np.allclose(self.knee[k], self.lift[k], atol=1e-9):
            return [self.lift[k]]
        return [self.knee[k], self.lift[k]]

    def down(self, k: int) -> list[np.ndarray]:
        """Joint points of row k's way down to its retract point: the lift point, the knee."""
        return self.up(k)[::-1]


def stops(scene: Scene, q: np.ndarray, ball: np.ndarray, body_tool: np.ndarray | None = None) -> Stops:
    """The retract, knee and lift joints of every row (validation rows: the row's joints),
    backing off along `body_tool` (tool frame; None: the device body −(1,1,1)/√3): the knee
    `knee_distance` up the body (or less, where that already reaches `safe_height` above the
    ball), the lift point straight up in {W} from it to `safe_height` above the ball, the tool's
    orientation kept. The corridor is the body's segment from the ball's centre to 1 mm past
    the knee."""
    q = np.atleast_2d(q)
    T = fk(scene.model, q)
    w = body_world(scene, T, body_tool)
    along = np.minimum(lift_distance(scene, w, 0.0), knee_distance(scene, body_tool))
    Tk = T + _shift(w, along)
    Tl = Tk.copy()
    Tl[:, 2, 3] += np.maximum(scene.geometry.safe_height - along * w[:, 2], 0.0)
    qr, okr = solve_batch(scene.model, (T + _shift(w, RETRACT_MM)), q)
    qk, okk = solve_batch(scene.model, Tk, q)
    ql, okl = solve_batch(scene.model, Tl, qk)
    cal = ball > 0
    qr, qk, ql = (np.where(cal[:, None], x, q) for x in (qr, qk, ql))
    ok = np.where(cal, okr & okk & okl, True)
    body = -np.ones(3) / math.sqrt(3.0) if body_tool is None else np.asarray(body_tool, float)
    body = body / np.linalg.norm(body)
    corridor = [(int(b), T[k, :3, 3], T[k, :3, 3] + (along[k] + 1.0) * w[k], body) if b > 0 else None
                for k, b in enumerate(ball)]
    return Stops(qr, ql, corridor, ok, qk)


def way_up_samples(st: Stops, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint samples (T·n, 6) of the way up of rows idx (n,) and the row of each (T·n,), T = 26:
    22 on the joint move retract → knee, densest near the ball (where a joint move bends the TCP
    out of the approach corridor), the knee, and 3 on the move knee → lift point. For screening
    (calib.safeplan.rows_screen); the swept moves are `rows_ok`'s."""
    t = np.r_[np.linspace(0.02, 0.4, 20), 0.6, 0.8, 1.0][:, None, None]
    t2 = np.array([0.25, 0.5, 0.75])[:, None, None]
    r, k, l = st.retract[idx], st.knee[idx], st.lift[idx]
    Q = np.concatenate([r + t * (k - r), k + t2 * (l - k)])
    return Q.reshape(-1, 6), np.tile(np.arange(len(idx)), len(t) + len(t2))


def _shift(w: np.ndarray, dist) -> np.ndarray:
    S = np.zeros((len(w), 4, 4))
    S[:, :3, 3] = np.asarray(dist).reshape(-1, 1) * w
    return S


#: Tool-frame directions of the extreme probing corrections the planner checks: ± each tool axis
#: (one indicator's correction) and the 8 diagonals (all three at once, TriCal.mod moves by any
#: correction vector shorter than max_step). Every direction is within 36.2° of one of them: at
#: max_step = 5 mm the unchecked part of the ball is ≤ 5·(1 − cos 36.2°) = 0.96 mm deep (§11).
AXIS_DIRS = np.concatenate([np.eye(3), -np.eye(3)])
CORRECTION_DIRS = np.concatenate([AXIS_DIRS, np.array([[x, y, z] for x in (1, -1) for y in (1, -1)
                                                       for z in (1, -1)], dtype=float) / np.sqrt(3.0)])


def _probe_targets(scene: Scene, q: np.ndarray, max_step: float, dirs: np.ndarray = AXIS_DIRS) -> np.ndarray:
    """Tool poses (len(dirs)·N, 4, 4), per row of q (N, 6) one at max_step from the probe pose
    along each of `dirs` (tool frame; default ± each tool axis, the extreme corrections along
    each indicator; the planner uses CORRECTION_DIRS)."""
    T = fk(scene.model, np.atleast_2d(q))
    out = np.repeat(T[:, None], len(dirs), axis=1)
    out[:, :, :3, 3] += max_step * np.einsum("di,nji->ndj", dirs, T[:, :3, :3])
    return out.reshape(-1, 4, 4)


def row_moves(scene: Scene, config: int, ball: int, q: np.ndarray, st_k: tuple, max_step: float,
              rho: np.ndarray) -> list[Move]:
    """The moves at one calibration row: approach, the probing corrections, the retract."""
    return rows_moves(scene, [config], [ball], q[None], [st_k], max_step, rho)[0]


def rows_moves(scene: Scene, configs, balls, qs: np.ndarray, stk: list, max_step: float,
               rho: np.ndarray) -> list[list[Move]]:
    """`row_moves` of many rows (their MoveL IK in one batch)."""
    n_lin = len(CORRECTION_DIRS) + 1
    lin_all = []
    if len(qs):
        qs = np.asarray(qs).reshape(-1, 6)
        targets = np.concatenate([_probe_targets(scene, qs, max_step, CORRECTION_DIRS).reshape(-1, n_lin - 1, 4, 4),
                                  fk(scene.model, np.array([qr for qr, _ in stk]))[:, None]], axis=1)
        lin_all = linear_samples(scene, np.repeat(qs, n_lin, axis=0), targets.reshape(-1, 4, 4), rho)
    out = []
    for r, (config, ball, q, (qr, corridor)) in enumerate(zip(configs, balls, qs, stk)):
        corr = [corridor]
        mk = lambda kind, instr, Q: Move(kind, config, instr, Q, None, tuple(corr), max_step + 1e-6)  # noqa: E731
        moves = [mk("approach", "MoveAbsJ", joint_samples(qr, q, rho))]
        lin = lin_all[r * n_lin:(r + 1) * n_lin]
        for Q, ok in lin[:-1]:
            # The correction leads the TCP to the ball's true centre: the ball moves with it.
            moves.append(Move("probing correction" if ok else "probing correction (no IK)", config, "MoveL", Q,
                              np.full(len(Q), -ball)))
        moves.append(mk("retract" if lin[-1][1] else "retract (no IK)", "MoveL", lin[-1][0]))
        out.append(moves)
    return out


def transfer_moves(scene: Scene, config: int, points: list[np.ndarray], corridors: list,
                   radius: float, rho: np.ndarray, kind: str = "transfer") -> list[Move]:
    """MoveAbsJ legs through the joint points (start, via-points…, end)."""
    out = []
    for a, b in zip(points[:-1], points[1:]):
        Q = joint_samples(a, b, rho)
        out.append(Move(kind, config, "MoveAbsJ", Q, None, tuple(corridors), radius))
    return out


def campaign_moves(scene: Scene, campaign: Campaign, max_step: float, rho: np.ndarray | None = None,
                   st: Stops | None = None) -> list[Move]:
    """Every move of the campaign in order (the first row's move-in starts at its first via-point)."""
    rho = reach_bounds(scene) if rho is None else rho
    st = stops(scene, campaign.q, campaign.ball) if st is None else st
    moves: list[Move] = []
    cal = [k for k in range(len(campaign.q)) if campaign.ball[k] > 0]
    at_rows = dict(zip(cal, rows_moves(scene, [int(campaign.config[k]) for k in cal], [int(campaign.ball[k]) for k in cal],
                                       campaign.q[cal], [(st.retract[k], st.corridor[k]) for k in cal], max_step, rho)))
    for k in range(len(campaign.q)):
        cfg, b = int(campaign.config[k]), int(campaign.ball[k])
        via = campaign.via[k] if k < len(campaign.via) else np.zeros((0, 6))
        corridors = [c for c in ([st.corridor[k - 1]] if k else []) + [st.corridor[k]] if c is not None]
        start = [st.retract[k - 1]] if k else []
        end = [st.retract[k]] if b > 0 else [campaign.q[k]]
        pts = start + list(via) + end
        if len(pts) >= 2:
            moves += transfer_moves(scene, cfg, pts, corridors, max_step + 1e-6, rho)
        if b > 0:
            moves += at_rows[k]
    return moves


def check_campaign(scene: Scene, campaign: Campaign, max_step: float) -> list[MoveCheck]:
    """`check_moves` of every move of the campaign."""
    return check_moves(scene, campaign_moves(scene, campaign, max_step))


# -- routes ---------------------------------------------------------------------------
def route_between(scene: Scene, st: Stops, i: int | None, k: int, max_step: float,
                  rho: np.ndarray) -> np.ndarray | None:
    """Joint via-points (m, 6) for the move from row i's retract point (None: unknown start)
    into row k, or None if no candidate route is clear."""
    cors = [c for c in ([st.corridor[i]] if i is not None else []) + [st.corridor[k]] if c is not None]
    head = st.up(i) if i is not None and st.corridor[i] is not None else []
    tail = st.down(k) if st.corridor[k] is not None else []
    if i is None:
        return np.array(tail).reshape(-1, 6)
    return route_joints(scene, st.retract[i], st.retract[k], head, tail, cors, max_step, rho)


def route_joints(scene: Scene, start: np.ndarray, goal: np.ndarray, head: list, tail: list, cors: list,
                 max_step: float, rho: np.ndarray) -> np.ndarray | None:
    """Joint via-points (m, 6) for the MoveAbsJ legs from `start` to `goal` through the fixed
    points `head` (after start) and `tail` (before goal), straight across or raised, the first
    candidate whose legs keep the clearance; None if none does. `cors`: the approach corridors.
    Checked on the scene given (the planners pass calib.collision.planning_scene; the bridge's
    ROUTE from where the robot stands, calib.startroute, the plain one)."""
    ends = head + tail
    # Candidate via lists, simplest first: straight across at the safe height, then raised.
    cands = [ends]
    a, b = (head or [start])[0], (tail or [goal])[0]
    for d2, d3 in RAISES_DEG:
        d = np.array([0.0, d2, d3, 0.0, 0.0, 0.0])
        mid = (a + b) / 2 + d
        cands.append(head + [mid] + tail)
        cands.append(head + [a + d, b + d] + tail)
    return first_clear_vias(scene, start, goal, cands, cors, max_step, rho)


def first_clear_vias(scene: Scene, start: np.ndarray, goal: np.ndarray, candidates, cors: list,
                     max_step: float, rho: np.ndarray) -> np.ndarray | None:
    """The first via-point list (m, 6) of `candidates` inside the joint limits whose MoveAbsJ legs
    from `start` through it to `goal` keep `[geometry] clearance` on the scene given; None if none."""
    radius = max_step + 1e-6
    lim = scene.model.joint_limits
    for vias in candidates:
        if any(np.any(v < lim[:, 0]) or np.any(v > lim[:, 1]) for v in vias):
            continue
        legs = transfer_moves(scene, 0, [start] + list(vias) + [goal], cors, radius, rho)
        if all(c.clearance >= scene.geometry.clearance for c in check_moves(scene, legs)):
            return np.array(vias).reshape(-1, 6)
    return None


# -- travel time and order --------------------------------------------------------------
def joint_move_time(q0: np.ndarray, q1: np.ndarray, tcp_mm: float = 0.0, speed_mm_s: float = TRAVEL_SPEED_MM_S) -> float:
    """Seconds for a joint move: the slowest axis at its maximum speed, or the TCP's path at the
    programmed speed, whichever is longer (no acceleration phases)."""
    axes = float(np.max(np.abs(np.asarray(q1) - q0) / IRB120_MAX_SPEED_DEG_S))
    return max(axes, tcp_mm / speed_mm_s)


def moves_time(scene: Scene, moves: list[Move]) -> float:
    """Simulated travel time (s) of the moves: TCP path length at the module's speeds (probe
    speed for the moves at a ball), bounded below by the axes' maximum speeds."""
    total = 0.0
    for m in moves:
        p = fk(scene.model, m.q[:: max(1, len(m.q) // 50)] if len(m.q) > 2 else m.q)[:, :3, 3]
        length = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
        speed = TRAVEL_SPEED_MM_S if m.kind == "transfer" else PROBE_SPEED_MM_S
        total += joint_move_time(m.q[0], m.q[-1], length, speed)
    return total


def tour_order(q: np.ndarray, start: int = 0) -> np.ndarray:
    """A short joint-space tour (indices) over configurations q (N, 6): nearest neighbour by the
    slowest axis's time, then 2-opt improvement. Deterministic."""
    n = len(q)
    if n <= 2:
        return np.arange(n)
    D = np.max(np.abs(q[:, None, :] - q[None, :, :]) / IRB120_MAX_SPEED_DEG_S, axis=2)
    order = [start]
    left = set(range(n)) - {start}
    while left:
        last = order[-1]
        nxt = min(left, key=lambda j: (D[last, j], j))
        order.append(nxt)
        left.remove(nxt)
    order = np.array(order)
    improved = True
    rounds = 0
    while improved and rounds < 50:
        improved = False
        rounds += 1
        for i in range(1, n - 1):
            a, b = order[i - 1], order[i]
            c = order[i + 1:]
            d = np.append(order[i + 2:], -1)
            # Reverse order[i..j]: edges (a,b) and (c_j, d_j) become (a,c_j) and (b,d_j).
            dd = np.where(d >= 0, D[b, np.maximum(d, 0)] - D[c, np.maximum(d, 0)], 0.0)
            gain = D[a, b] - D[a, c] - dd
            j = int(np.argmax(gain))
            if gain[j] > 1e-9:
                order[i:i + 2 + j] = order[i:i + 2 + j][::-1]
                improved = True
    return order
