"""Safe routes of the repeatability stage (TriCalRepeat, docs/conventions.md §6.4, §11).

Per row TriCalRepeat follows the row's joint via-points (VIA), which pass the cell's start pose
(`start_pose`: [repeatability] start, else `REPEAT_START_DEG` where clear, else an automatic
clear pose; TriCalData.mod's trRepeatStart carries the same value to the controller), then moves to the retract point of the row's
approach direction, onto the pose, and back off along the device body (MoveL). The via-points
of a row are: the route from the previous row's retract point up its body to the knee, up to the
lift point and on to the start pose (the *back leg*, absent on the first row), the start pose, and
the route from the start pose through the lift point and knee of the row's pose and direction
(the *forward leg*; calib.route.Stops up/down). The
forward leg is a function of the pose and direction only, so every cycle comes to a pose along
the same path (ISO 9283). Units: mm, degrees.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from calib.collision import Scene, planning_scene
from calib.plan import PlanError
from calib.motion import Move, check_moves, joint_samples, linear_samples, reach_bounds
from calib.model import fk
from calib.route import Stops, route_joints, stops, transfer_moves

#: The default start pose of every repeatability cycle (deg), where clear in the cell (`start_pose`).
REPEAT_START_DEG = np.array([0.0, 0.0, 0.0, 0.0, 30.0, 0.0])

#: TriCalRepeat's approach directions 0..2 (tool frame, unit): the retract point lies
#: trRetract mm along them from the pose (trRepeatJoints).
DIRECTIONS_TOOL = np.array([[-1.0, -1.0, -1.0], [-2.0, -1.0, -1.0], [-1.0, -2.0, -1.0]])
DIRECTIONS_TOOL /= np.linalg.norm(DIRECTIONS_TOOL, axis=1, keepdims=True)


#: The automatic start pose's TCP heights above the ball plane, as multiples of `safe_height`.
AUTO_HEIGHTS = (1.5, 2.0, 1.0, 2.5, 3.0)
#: Turns (deg) of the device about the vertical tried for the automatic start pose.
AUTO_TURNS = tuple(range(0, 360, 30))


@dataclass(frozen=True)
class StartPose:
    """TriCalRepeat's start pose (trRepeatStart): joints (6,) deg and where it came from:
    "cell" ([repeatability] start), "default" (REPEAT_START_DEG, clear in the cell) or
    "automatic" (the default is not clear: `auto_start`)."""

    q: np.ndarray
    how: str

    def describe(self) -> str:
        q = "[" + ", ".join(f"{v:g}" for v in np.round(self.q, 3)) + "]"
        return {"cell": f"start pose {q} deg ([repeatability] start)",
                "default": f"start pose {q} deg (the default)",
                "automatic": f"start pose {q} deg (automatic: the default {REPEAT_START_DEG.tolist()} is not clear "
                             f"in this cell; a pose above the balls' centroid)"}[self.how]


def _blocked(scene: Scene, q: np.ndarray) -> str | None:
    """Why joints q (6,) do not keep the cell's clearance (closest pair), or None if they do."""
    from calib.collision import clearances

    c = clearances(scene, np.asarray(q, dtype=float)[None], np.zeros(1, dtype=int))
    need = scene.geometry.clearance
    if c.min[0] >= need:
        return None
    k = int(c.pair[0])
    a, b = (_body_name(scene, n) for n in scene.pair_names[k])
    if k < len(scene.moving) * len(scene.fixed_names):
        obstacles = {o.name for o in scene.geometry.obstacles}
        f = scene.pair_names[k][1]
        b = f"obstacle '{f}'" if f in obstacles else ("the floor" if f == "floor" else f)
    d = float(c.min[0])
    return (f"{a} is {-d:.1f} mm into {b}" if d < 0 else
            f"{a} keeps {d:.1f} mm from {b} (< [geometry] clearance {need:g} mm)")


def _body_name(scene: Scene, name: str) -> str:
    """A moving body as the operator says it: "the device's fixture", "the robot's link 3"."""
    return f"the device's {name}" if name in scene.geometry.device.names else f"the robot's {name}"


def auto_start(scene: Scene) -> np.ndarray | None:
    """A clear start pose (6,) deg: the TCP above the balls' centroid (AUTO_HEIGHTS ×
    `safe_height` above the ball plane) with the device body pointing straight up, turned
    about the vertical by AUTO_TURNS; IK nearest REPEAT_START_DEG, the clearest candidate of
    the first height that has a clear one. None if none is clear."""
    from calib.collision import clearances
    from calib.ik import solve_batch
    from calib.route import body_world

    c = scene.world.sphere_c.mean(axis=0)
    T0 = fk(scene.model, REPEAT_START_DEG[None])[0]
    # Rotate the default's tool orientation so that its body points up (+z of {W}).
    w = body_world(scene, T0[None])[0]
    R_up = _rotation_onto(w, np.array([0.0, 0.0, 1.0])) @ T0[:3, :3]
    for h in AUTO_HEIGHTS:
        Ts = []
        for turn in AUTO_TURNS:
            t = np.radians(turn)
            Rz = np.array([[np.cos(t), -np.sin(t), 0.0], [np.sin(t), np.cos(t), 0.0], [0.0, 0.0, 1.0]])
            T = np.eye(4)
            T[:3, :3] = Rz @ R_up
            T[:3, 3] = c + np.array([0.0, 0.0, h * scene.geometry.safe_height])
            Ts.append(T)
        Ts = np.array(Ts)
        q, ok = solve_batch(scene.model, Ts, np.repeat(REPEAT_START_DEG[None], len(Ts), axis=0))
        if not ok.any():
            continue
        q = q[ok]
        d = clearances(scene, q, np.zeros(len(q), dtype=int)).min
        if d.max() >= scene.geometry.clearance:
            return np.round(q[int(np.argmax(d))], 3)
    return None


def _rotation_onto(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The smallest rotation (3, 3) taking unit vector u onto unit vector v."""
    u, v = u / np.linalg.norm(u), v / np.linalg.norm(v)
    k = np.cross(u, v)
    s, c = np.linalg.norm(k), float(u @ v)
    if s < 1e-12:
        return np.eye(3) if c > 0 else -np.eye(3) + 2 * np.outer(_perp(u), _perp(u))
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]]) / s
    return np.eye(3) + s * K + (1 - c) * K @ K


def _perp(u: np.ndarray) -> np.ndarray:
    p = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
    return p / np.linalg.norm(p)


def start_pose(scene: Scene, cell_start=None) -> StartPose:
    """The cell's start pose: `[repeatability] start` (cell_start, deg) if given, refused by
    name when not clear; else REPEAT_START_DEG if clear; else `auto_start`. PlanError if no
    clear one is found."""
    if cell_start is not None:
        q = np.asarray(cell_start, dtype=float)
        why = _blocked(scene, q)
        if why is not None:
            raise PlanError(f"[repeatability] start: {why}; choose a start pose clear of the cell")
        return StartPose(q, "cell")
    why = _blocked(scene, REPEAT_START_DEG)
    if why is None:
        return StartPose(REPEAT_START_DEG.copy(), "default")
    q = auto_start(scene)
    if q is None:
        raise PlanError(f"[repeatability] start: the default start pose {REPEAT_START_DEG.tolist()} is not clear "
                        f"({why}) and no clear pose above the balls was found; set [repeatability] start "
                        f"to a pose clear of the cell")
    return StartPose(q, "automatic")


def cell_start_pose(cell, scene: Scene | None = None) -> StartPose:
    """`start_pose` of a Cell (calib.cell): its [repeatability] start, its scene."""
    from calib.collision import scene_for_cell

    return start_pose(scene_for_cell(cell) if scene is None else scene, cell.repeatability.get("start"))


def cell_start_joints(cell, scene: Scene | None = None) -> np.ndarray:
    """The joints (6,) deg the controller starts TriCalRepeat from in the cell (trRepeatStart):
    `cell_start_pose`'s, or a [repeatability] start that is not clear kept as given (the
    controller still has it; plans and checks then report it)."""
    try:
        return cell_start_pose(cell, scene).q
    except PlanError:
        return np.asarray(cell.repeatability.get("start", REPEAT_START_DEG), dtype=float)


def direction_stops(scene: Scene, q: np.ndarray, ball: np.ndarray, direction: int) -> Stops:
    """Retract, knee and lift joints of the poses q (N, 6) along approach direction 0..2."""
    return stops(scene, q, ball, DIRECTIONS_TOOL[direction])


def _radius(max_step: float) -> float:
    return max_step + 1e-6


def forward_leg(scene: Scene, st: Stops, k: int, max_step: float, rho: np.ndarray,
                start: np.ndarray = REPEAT_START_DEG) -> np.ndarray | None:
    """Via-points (m, 6) from the start pose to row k's retract point of `st`'s direction
    (ending at its lift point and knee, `st.down(k)`), or None if no candidate is clear. On the planner's scene."""
    return route_joints(planning_scene(scene), start, st.retract[k], [], st.down(k), [st.corridor[k]], max_step, rho)


def back_leg(scene: Scene, st0: Stops, k: int, max_step: float, rho: np.ndarray,
             start: np.ndarray = REPEAT_START_DEG) -> np.ndarray | None:
    """Via-points (m, 6) from row k's retract point up through its knee (direction 0) to the start
    pose (the start pose itself excluded), or None if no candidate is clear. On the planner's scene."""
    return route_joints(planning_scene(scene), st0.retract[k], start, st0.up(k), [], [st0.corridor[k]], max_step, rho)


def _approach(scene: Scene, config: int, qr: np.ndarray, q: np.ndarray, corridor, max_step: float,
              rho: np.ndarray) -> Move:
    return Move("approach", config, "MoveAbsJ", joint_samples(qr, q, rho), None, (corridor,), _radius(max_step))


def routable(scene: Scene, q: np.ndarray, ball: np.ndarray, directions: int, max_step: float,
             start: np.ndarray = REPEAT_START_DEG) -> np.ndarray:
    """(N,) bool: every repeatability move of each pose is clear: the back leg to the start
    pose and, per direction, the forward leg and the joint move from its retract point onto the
    pose (the move along the body, the retreat and the lift are calib.safeplan.rows_ok's)."""
    scene = planning_scene(scene)  # clearance + model margin (§11)
    q = np.atleast_2d(q)
    rho = reach_bounds(scene)
    sts = [direction_stops(scene, q, ball, d) for d in range(directions)]
    ok = np.array([bool(all(s.ok[k] for s in sts)) for k in range(len(q))], dtype=bool)
    for k in np.nonzero(ok)[0]:
        if back_leg(scene, sts[0], k, max_step, rho, start) is None:
            ok[k] = False
            continue
        for d, st in enumerate(sts):
            if forward_leg(scene, st, k, max_step, rho, start) is None:
                ok[k] = False
                break
            if d and any(c.clearance < scene.geometry.clearance for c in check_moves(
                    scene, [_approach(scene, 0, st.retract[k], q[k], st.corridor[k], max_step, rho)])):
                ok[k] = False
                break
    return ok


def repeat_acceptor(scene: Scene, max_step: float, directions: int, start: np.ndarray = REPEAT_START_DEG):
    """calib.plan's admissibility filter for repeatability poses: calib.safeplan.rows_ok and
    `routable` (the latter only where the former holds)."""
    from calib.safeplan import rows_ok

    def accept(q: np.ndarray, ball: np.ndarray) -> np.ndarray:
        ok = rows_ok(scene, q, ball, max_step)
        idx = np.nonzero(ok)[0]
        if len(idx):
            ok[idx] = routable(scene, np.atleast_2d(q)[idx], np.asarray(ball)[idx], directions, max_step, start)
        return ok

    return accept


def repeat_vias(scene: Scene, pose: np.ndarray, pose_q: np.ndarray, pose_ball: np.ndarray,
                direction: np.ndarray, max_step: float, start: np.ndarray = REPEAT_START_DEG) -> list[np.ndarray]:
    """Per row (its pose index into pose_q/pose_ball and its direction) the via-points of
    TriCalRepeat: back leg of the previous row's pose, the start pose, forward leg. Raises
    PlanError if a leg has no clear route (`repeat_acceptor` keeps such poses out)."""
    rho = reach_bounds(scene)
    dirs = sorted(set(int(d) for d in direction))
    sts = {d: direction_stops(scene, pose_q, pose_ball, d) for d in set(dirs) | {0}}
    fwd, back = {}, {}
    out = []
    prev = None
    for p, d in zip(pose, direction):
        p, d = int(p), int(d)
        if (p, d) not in fwd:
            fwd[p, d] = forward_leg(scene, sts[d], p, max_step, rho, start)
        if prev is not None and prev not in back:
            back[prev] = back_leg(scene, sts[0], prev, max_step, rho, start)
        if fwd[p, d] is None or (prev is not None and back[prev] is None):
            raise PlanError(f"repeatability pose {p} direction {d}: no clear route from or to the start pose")
        v = [] if prev is None else list(back[prev])
        out.append(np.array(v + [np.asarray(start, dtype=float)] + list(fwd[p, d])).reshape(-1, 6))
        prev = p
    return out


def repeat_moves(scene: Scene, q: np.ndarray, ball: np.ndarray, direction: np.ndarray, via: list[np.ndarray],
                 max_step: float, config: np.ndarray | None = None) -> list[Move]:
    """Every move TriCalRepeat commands for the rows (q (N, 6), ball, direction, via-points), in
    order: the via legs (from the previous row's retract point; the first row from its first
    via-point), the joint moves to the direction's retract point and onto the pose, and the
    retreat along the body (MoveL)."""
    q = np.atleast_2d(q)
    rho = reach_bounds(scene)
    config = np.arange(1, len(q) + 1) if config is None else config
    st0 = stops(scene, q, ball)
    sts = {d: direction_stops(scene, q, ball, d) for d in set(int(d) for d in direction)}
    lin = linear_samples(scene, q, fk(scene.model, st0.retract), rho)
    moves: list[Move] = []
    for k in range(len(q)):
        cfg, d = int(config[k]), int(direction[k])
        st = sts[d]
        cors = [c for c in ([st0.corridor[k - 1]] if k else []) + [st.corridor[k]] if c is not None]
        pts = ([st0.retract[k - 1]] if k else []) + list(via[k]) + [st.retract[k]]
        moves += transfer_moves(scene, cfg, pts, cors, _radius(max_step), rho)
        moves.append(_approach(scene, cfg, st.retract[k], q[k], st.corridor[k], max_step, rho))
        Q, ok = lin[k]
        moves.append(Move("retract" if ok else "retract (no IK)", cfg, "MoveL", Q, None, (st0.corridor[k],),
                          _radius(max_step)))
    return moves

