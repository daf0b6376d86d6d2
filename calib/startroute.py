"""Routes from wherever the robot stands: the bridge's `ROUTE` (docs/conventions.md §7, §11).

After a (re)start TriCal.mod backs the device off along its body (trRetractHere) and asks the
bridge for a route from there into the next configuration of its plan: the plan's own
via-points into that configuration start at the previous row's retract point, not where the
robot stands. The route lifts the TCP up the device axis to `[geometry] safe_height` above
the ball plane (straight up in {W} when the body does not point up; no lift when the TCP is
already that high), then crosses to the row like the planner's routes between rows
(`calib.route.route_joints`: straight across, else raised through via-points; axes 4 and 6 the
short way; when every one of those is blocked, the detours of `detour_vias`: axis 1 turned
first or last, through the repeatability start pose or above the balls' centroid, raised),
every MoveAbsJ leg swept-checked as `trical plan --check` does. A calibration row
is routed through its lift point and knee (calib.route.Stops.down; the controller then goes to its retract point and onto the ball),
a validation row (ball 0) to its joints, and a row whose own via-points pass the cell's
repeatability start pose (TriCalRepeat; calib.repeatroute.cell_start_pose) to the start pose, continuing with the row's
via-points from there. Units: mm, degrees.
"""
from __future__ import annotations

import numpy as np

from bridge.errors import NoRouteError
from bridge.plan import Configuration
from calib.collision import Scene, scene_for_cell
from calib.ik import solve_batch
from calib.model import fk
from calib.motion import check_moves, reach_bounds
from calib.repeatroute import DIRECTIONS_TOOL, REPEAT_START_DEG
from calib.route import RAISES_DEG, body_world, first_clear_vias, knee_distance, route_joints, stops, transfer_moves

#: The controller's test that a via-point is the start pose (TriCal.mod's trSameJoints), deg.
SAME_JOINTS_DEG = 0.01
#: The body's {W} z component below which the lift goes straight up instead of up the body.
MIN_UP = 0.2


def start_index(via: np.ndarray, start: np.ndarray = REPEAT_START_DEG) -> int | None:
    """Index of the first via-point (m, 6) at the repeatability start pose, or None."""
    hit = np.nonzero(np.all(np.abs(np.asarray(via).reshape(-1, 6) - start) < SAME_JOINTS_DEG, axis=1))[0]
    return int(hit[0]) if len(hit) else None


def lift_heads(scene: Scene, q_here: np.ndarray) -> list[list[np.ndarray]]:
    """Candidate first via-points from joints q_here, best first: the TCP up the device body to
    the safe height; up the body to the knee of the nearest ball (calib.route.knee_distance from
    its centre) and from there straight up to the safe height, as the planner's way up goes;
    straight up to it; none (each an IK solution near q_here inside the limits)."""
    T = fk(scene.model, q_here[None])
    p = T[0, :3, 3]
    h = scene.geometry.safe_height
    if p[2] >= h:
        return [[]]
    w = body_world(scene, T)[0]
    ups = [[w * (h - p[2]) / w[2]]] if w[2] > MIN_UP else []
    centres = scene.world.sphere_c
    c = centres[int(np.argmin(np.linalg.norm(centres - p, axis=1)))]
    along = knee_distance(scene) - float((p - c) @ w)  # the rest of the way up the body to the knee
    if along > 0.0 and w[2] > 0.0 and p[2] + along * w[2] < h:
        up_knee = along * w
        ups.append([up_knee, up_knee + np.array([0.0, 0.0, h - p[2] - up_knee[2]])])
    ups.append([np.array([0.0, 0.0, h - p[2]])])
    heads = []
    for offsets in ups:
        Ts = np.repeat(T, len(offsets), axis=0)
        Ts[:, :3, 3] += np.array(offsets)
        q, ok = solve_batch(scene.model, Ts, np.repeat(q_here[None], len(offsets), axis=0))
        if ok.all():
            heads.append(list(q))
    return heads + [[]]


def detour_vias(a: np.ndarray, b: np.ndarray, extra: list[np.ndarray]) -> list[list[np.ndarray]]:
    """Middle via-point lists from a (after the lift) to b (the goal's first point), tried when
    calib.route.route_joints' straight and raised candidates are blocked: axis 1 turned first
    (arm at a's shape) or last (arm already at b's shape), each also raised; through each of the
    `extra` joint points (e.g. the repeatability start pose, the pose above the balls' centroid),
    also raised. Simplest first."""
    turn_first, turn_last = a.copy(), b.copy()
    turn_first[0], turn_last[0] = b[0], a[0]
    out: list[list[np.ndarray]] = [[turn_first], [turn_last]]
    out += [[e] for e in extra]
    for d2, d3 in RAISES_DEG:
        d = np.array([0.0, d2, d3, 0.0, 0.0, 0.0])
        out += [[a + d, turn_first + d, b + d], [a + d, turn_last + d, b + d],
                [a + d, turn_first + d], [turn_last + d, b + d]]
        out += [[a + d, e + d, b + d] for e in extra] + [[e + d] for e in extra]
    return out


def centroid_pose(scene: Scene, q_near: np.ndarray) -> np.ndarray | None:
    """Joints (deg) with the TCP above the balls' centroid at the safe height, the tool's
    orientation of q_near (nearest IK branch), or None."""
    T = fk(scene.model, q_near[None])
    T[0, :3, 3] = np.r_[np.mean(scene.world.sphere_c[:, :2], axis=0), scene.geometry.safe_height]
    q, ok = solve_batch(scene.model, T, q_near[None])
    return q[0] if ok[0] else None


def start_corridors(scene: Scene, q_here: np.ndarray, body_dirs: np.ndarray) -> list:
    """The corridors the device may have come off at q_here: from the ball nearest the TCP up
    each approach direction (tool frame, unit rows) to the safe height and beyond."""
    T = fk(scene.model, q_here[None])
    p = T[0, :3, 3]
    centres = scene.world.sphere_c
    b = int(np.argmin(np.linalg.norm(centres - p, axis=1)))
    c = centres[b]
    reach = float(np.linalg.norm(p - c)) + scene.geometry.safe_height + 1.0
    return [(b + 1, c, c + reach * (T[0, :3, :3] @ d)) for d in body_dirs]


class StartRouter:
    """The bridge's route planner (bridge.server.Router) for one cell: `router(planned, here)`
    → via-points (deg) into the planned configuration from joints `here` (deg), or
    NoRouteError saying why."""

    def __init__(self, scene: Scene, max_step: float, repeat_start: np.ndarray = REPEAT_START_DEG) -> None:
        self.scene = scene
        self.max_step = float(max_step)
        self.repeat_start = np.asarray(repeat_start, dtype=float)
        self.rho = reach_bounds(scene)

    @classmethod
    def for_cell(cls, cell) -> "StartRouter":
        """The router of a Cell (calib.cell): its geometry, model, `[probe] max_step` and the
        repeatability start pose `trical plan --repeatability` routes through
        (calib.repeatroute.cell_start_pose; a pose it refuses is kept as given, so that
        campaigns are still served: no repeatability plan passes it)."""
        from calib.repeatroute import cell_start_joints

        scene = scene_for_cell(cell)
        return cls(scene, cell.probe["max_step"], cell_start_joints(cell, scene))

    def route(self, q_here: np.ndarray, q: np.ndarray, ball: int, via: np.ndarray,
              config: int = 0) -> np.ndarray:
        """Via-points (m, 6) from q_here into the row (q, ball, its plan via-points), or
        NoRouteError."""
        scene, q_here = self.scene, np.asarray(q_here, dtype=float)
        via = np.asarray(via, dtype=float).reshape(-1, 6)
        at_start = start_index(via, self.repeat_start)
        dirs = DIRECTIONS_TOOL if at_start is not None else DIRECTIONS_TOOL[:1]
        cors = start_corridors(scene, q_here, dirs)
        if at_start is not None:
            goal, tail, rest = self.repeat_start, [], list(via[at_start:])
        elif ball > 0:
            st = stops(scene, np.asarray(q, dtype=float)[None], np.array([ball]))
            if not st.ok[0]:
                raise NoRouteError(f"config {config} has no joints for its retract, knee or lift point")
            goal, tail, rest = st.retract[0], st.down(0), []
            cors.append(st.corridor[0])
        else:
            goal, tail, rest = np.asarray(q, dtype=float), [], []
        need = scene.geometry.clearance
        for head in lift_heads(scene, q_here):
            # Every candidate with this head starts with the leg up to it: a blocked lift is skipped whole.
            if head and check_moves(scene, transfer_moves(scene, 0, [q_here, head[0]], cors, self.max_step + 1e-6,
                                                          self.rho))[0].clearance < need:
                continue
            found = route_joints(scene, q_here, goal, head, tail, cors, self.max_step, self.rho)
            if found is not None:
                return np.array(list(found) + rest).reshape(-1, 6)
        for head in lift_heads(scene, q_here):
            found = self._detour(q_here, goal, head, tail, cors)
            if found is not None:
                return np.array(list(found) + rest).reshape(-1, 6)
        raise NoRouteError(self._why(q_here, goal, tail, cors))

    def _detour(self, q_here, goal, head, tail, cors) -> np.ndarray | None:
        """The first of detour_vias' candidates whose every leg (lift, detour, tail) stays inside
        the joint limits and keeps the clearance — the same swept check as route_joints."""
        scene = self.scene
        a, b = (head or [q_here])[0], (tail or [goal])[0]
        extra = [e for e in (self.repeat_start, centroid_pose(scene, b)) if e is not None
                 and not np.allclose(e, b) and not np.allclose(e, a)]
        return first_clear_vias(scene, q_here, goal, (head + mid + tail for mid in detour_vias(a, b, extra)),
                                cors, self.max_step, self.rho)

    def _why(self, q_here, goal, tail, cors) -> str:
        """What blocks the simplest route (up the body, straight across), for the message."""
        head = lift_heads(self.scene, q_here)[0]
        legs = transfer_moves(self.scene, 0, [q_here] + head + tail + [goal], cors, self.max_step + 1e-6, self.rho)
        worst = min(check_moves(self.scene, legs), key=lambda c: c.clearance)
        return (f"no clear route from here (direct {worst.clearance:.1f} mm, "
                f"{worst.bodies[0]} - {worst.bodies[1]})")

    def __call__(self, planned: Configuration, here) -> list[tuple[float, ...]]:
        found = self.route(np.asarray(here, dtype=float), np.asarray(planned.q_deg, dtype=float), planned.ball,
                           np.asarray(planned.via, dtype=float).reshape(-1, 6), planned.config)
        return [tuple(float(x) for x in v) for v in found]
