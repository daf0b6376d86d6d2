"""Collision-free plans: admissible configurations, their order, their routes, and the check of
any plan (docs/conventions.md §11). No argument parsing, no printing."""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from calib.collision import Scene, clearances, planning_scene, point_segment
from calib.model import PAPER_PARAMETERS, fk
from calib.motion import MAX_VIA, MoveCheck, _on_axis, check_moves, corridor_radius, reach_bounds
from calib.plan import Plan
from calib.route import Campaign, campaign_moves, route_between, rows_moves, stops, tour_order, transfer_moves


def static_ok(scene: Scene, q: np.ndarray, ball: np.ndarray) -> np.ndarray:
    """(N,) bool: the configurations keep the clearance (the contact zone may touch its ball)."""
    return clearances(scene, q, ball).min >= scene.geometry.clearance


def rows_ok(scene: Scene, q: np.ndarray, ball: np.ndarray, max_step: float) -> np.ndarray:
    """(N,) bool: probe pose, approach, probing corrections and retract keep the clearance, and
    the retract, knee and lift points exist and the way up through them (calib.route.Stops.up)
    keeps it (calibration rows); the pose alone for validation rows.
    On the planner's scene (`planning_scene`: clearance + model margin)."""
    scene = planning_scene(scene)
    q = np.atleast_2d(q)
    ok = static_ok(scene, q, ball)
    st = stops(scene, q, ball)
    ok &= st.ok
    rho = reach_bounds(scene)
    cal = np.nonzero(ok & (ball > 0))[0]
    moves, owner = [], []
    for k, m in zip(cal, rows_moves(scene, [int(k) for k in cal], [int(ball[k]) for k in cal], q[cal],
                                    [(st.retract[k], st.corridor[k]) for k in cal], max_step, rho)):
        # The way up through the knee to the lift point and back down, which every route takes.
        m = m + transfer_moves(scene, int(k), [st.retract[k]] + st.up(k), [st.corridor[k]], max_step + 1e-6, rho)
        moves += m
        owner += [k] * len(m)
    lifts = clearances(scene, st.lift[cal], np.zeros(len(cal), int)).min if len(cal) else np.zeros(0)
    ok[cal] &= lifts >= scene.geometry.clearance
    for k, c in zip(owner, check_moves(scene, moves)):
        if c.clearance < scene.geometry.clearance or "no IK" in c.kind:
            ok[k] = False
    return ok


def rows_screen(scene: Scene, q: np.ndarray, ball: np.ndarray, max_step: float) -> np.ndarray:
    """(N,) bool: a cheap necessary condition of `rows_ok` for calibration rows, static poses
    only: the probe pose keeps the clearance, the retract, knee and lift points exist and the lift
    point is clear, and so are 26 samples of the way up (calib.route.way_up_samples) and the end poses of the
    extreme probing corrections (`max_step` along ± each tool axis and the 8 diagonals,
    calib.route.CORRECTION_DIRS; the whole device may touch the probed ball; IK on the pose's branch).
    For screening candidate pools; the swept moves stay `rows_ok`'s. On the planner's scene
    (`planning_scene`)."""
    from calib.ik import solve_batch
    from calib.route import CORRECTION_DIRS, _probe_targets, way_up_samples

    scene = planning_scene(scene)
    q = np.atleast_2d(q)
    ball = np.asarray(ball, dtype=int)
    need = scene.geometry.clearance
    ok = static_ok(scene, q, ball)
    st = stops(scene, q, ball)
    ok &= st.ok
    idx = np.flatnonzero(ok)
    if idx.size:
        ok[idx] &= clearances(scene, st.lift[idx], np.zeros(idx.size, int)).min >= need
    idx = np.flatnonzero(ok)
    if idx.size:  # the way up, retract → knee → lift point (MoveAbsJ)
        Q, at = way_up_samples(st, idx)
        # each row's own corridor (contact_along of one corridor, for all rows at once)
        centre = np.array([st.corridor[k][1] for k in idx])
        top = np.array([st.corridor[k][2] for k in idx])
        TQ = fk(scene.model, Q)
        radius = corridor_radius(scene, max_step + 1e-6)
        inside = point_segment(TQ[:, :3, 3], centre[at], top[at]) <= radius
        body = np.array([st.corridor[k][3] for k in idx])  # and on the device's current axis
        inside &= _on_axis(TQ[:, :3, 3], TQ[:, :3, :3], centre[at], body[at], radius)
        contact = np.where(inside, np.array([st.corridor[k][0] for k in idx])[at], 0)
        d = clearances(scene, Q, contact).min.reshape(-1, idx.size)
        ok[idx] &= d.min(axis=0) >= need
    idx = np.flatnonzero(ok)
    if idx.size:
        nd = len(CORRECTION_DIRS)
        T = _probe_targets(scene, q[idx], max_step, CORRECTION_DIRS)
        near = np.repeat(q[idx], nd, axis=0)
        qe, oke = solve_batch(scene.model, T, near)
        ce = clearances(scene, np.where(oke[:, None], qe, near), -np.repeat(ball[idx], nd)).min
        ok[idx] &= (oke & (ce >= need)).reshape(-1, nd).all(axis=1)
    return ok


def acceptor(scene: Scene, max_step: float):
    """A filter for calib.plan's generators: candidates (q (N, 6), ball (N,)) → ok (N,)."""
    return lambda q, ball: rows_ok(scene, q, ball, max_step)


def shortest_wrist(q: np.ndarray, limits: np.ndarray, margin_deg: float | None = None) -> np.ndarray:
    """Axis 6 of each row shifted by ±360° (same pose) towards the previous row, within the
    limits by `margin_deg` (default the plans' limit margin, calib.plan.PlanSettings): a row
    turned to the very limit (q6 = −399.8° of ±400°) leaves its probing corrections no IK."""
    from calib.plan import DEFAULT_PLAN_SETTINGS

    m = DEFAULT_PLAN_SETTINGS.limit_margin_deg if margin_deg is None else float(margin_deg)
    q = np.array(q, dtype=float)
    for k in range(1, len(q)):
        best = q[k, 5]
        for c in (q[k, 5] - 360.0, q[k, 5] + 360.0):
            if limits[5, 0] + m <= c <= limits[5, 1] - m and abs(c - q[k - 1, 5]) < abs(best - q[k - 1, 5]):
                best = c
        q[k, 5] = best
    return q


def plain_route(st, n: int) -> list[np.ndarray]:
    """Via-points of the plain safe route: up through the previous row's knee to its lift point,
    across to this row's lift point and down to its knee (calibration rows, calib.route.Stops
    up/down), nothing for validation rows."""
    out = []
    for k in range(n):
        v = (st.up(k - 1) if k and st.corridor[k - 1] is not None else []) + \
            (st.down(k) if st.corridor[k] is not None else [])
        out.append(np.array(v).reshape(-1, 6))
    return out


def campaign_time(scene: Scene, q: np.ndarray, ball: np.ndarray, via: list[np.ndarray] | None = None) -> float:
    """Simulated travel time (s) of the campaign (the plain route if `via` is None): every
    joint move at the travel speed or the slowest axis's maximum, the approach and the retract
    at the probe speed (no corrections, no dwell)."""
    from calib.motion import RETRACT_MM
    from calib.route import PROBE_SPEED_MM_S, TRAVEL_SPEED_MM_S, joint_move_time

    st = stops(scene, q, ball)
    via = plain_route(st, len(q)) if via is None else via
    total = 0.0
    for k in range(len(q)):
        pts = ([st.retract[k - 1]] if k else []) + list(via[k]) + [st.retract[k] if ball[k] > 0 else q[k]]
        for a, b in zip(pts[:-1], pts[1:]):
            t = np.linspace(0.0, 1.0, 12)[:, None]
            p = fk(scene.model, a + t * (b - a))[:, :3, 3]
            total += joint_move_time(a, b, float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))), TRAVEL_SPEED_MM_S)
        if ball[k] > 0:
            total += 2 * RETRACT_MM / PROBE_SPEED_MM_S
    return total



@dataclass(frozen=True)
class SafePlan:
    """The plan written (ordered, routed), the travel times before and after ordering (s) and
    the configurations dropped for want of a clear route (their original config numbers)."""

    plan: Plan
    time_before: float
    time_after: float
    dropped: tuple[int, ...]


def make_safe(scene: Scene, plan: Plan, max_step: float, order: bool = True) -> SafePlan:
    """Order the plan's rows by a joint-space tour, turn the wrist the short way, and route every
    move (plain route, raised via-points where it is not clear); rows with no clear route are
    dropped. Config numbers are 1..N in the new order. On the planner's scene (`planning_scene`)."""
    scene = planning_scene(scene)
    lim = scene.model.joint_limits
    q, ball = plan.q.copy(), plan.ball.copy()
    before = campaign_time(scene, shortest_wrist(q, lim), ball)
    idx = tour_order(q) if order else np.arange(len(q))
    q, ball, orig = shortest_wrist(q[idx], lim), ball[idx], plan.config[idx]
    st = stops(scene, q, ball)
    rho = reach_bounds(scene)
    keep, vias, dropped = [], [], []  # routes on the planner's scene (route_between)
    prev = None
    for k in range(len(q)):
        v = route_between(scene, st, prev, k, max_step, rho)
        if v is None:
            dropped.append(int(orig[k]))
            continue
        keep.append(k)
        vias.append(v)
        prev = k
    keep = np.array(keep, dtype=int)
    q2, b2 = q[keep], ball[keep]
    after = campaign_time(scene, q2, b2, vias)
    out = Plan(config=np.arange(1, len(keep) + 1), ball=b2, q=q2,
               T_world_tool=None, kind=plan.kind, via=tuple(vias))
    return SafePlan(out, before, after, tuple(dropped))


@dataclass(frozen=True)
class CampaignPlan:
    """A calibration plan as `trical plan` writes it: `safe` is the ordered, routed plan before
    the reference rows; `plan` the plan to run (reference rows in, every move routed again);
    `dropped_references` the reference rows left out for want of a clear route."""

    plan: Plan
    safe: SafePlan
    dropped_references: tuple[int, ...]


#: How `trical plan` and the demo choose a campaign's configurations unless told otherwise
#: (`--select`, cell `[plan] select`): by observability from a collision-free pool.
DEFAULT_SELECT = "target"
#: Smaller plans are drawn at random unless a criterion is asked for: a selected design near the
#: minimum (11 for 31 parameters) makes every measurement essential, and leaving one out (the
#: cross-validation of `trical crossval` and the certificate) no longer identifies.
DEFAULT_SELECT_MIN = 21


def plan_select(cell, select: str | None = None) -> str:
    """The selection criterion: `select`, else the cell's `[plan] select`, else DEFAULT_SELECT."""
    from calib.errors import InputError
    from calib.selection import SELECTIONS

    if select is None:
        select = cell.plan.get("select", DEFAULT_SELECT)
        if select not in SELECTIONS:
            raise InputError(f"{cell.source}: [plan] select: expected one of {', '.join(SELECTIONS)}, got {select!r}")
    if select not in SELECTIONS:
        raise InputError(f"--select: unknown criterion {select!r} (choose from {', '.join(SELECTIONS)})")
    return select


def selectable(n: int, model=None) -> bool:
    """Whether n measurements can be selected by observability: 3n equations for the arm's
    default parameter set (the paper's 31 on the IRB 120, calib.paramset.default_count; fewer
    leave the information matrix singular)."""
    from calib.paramset import default_count

    return 3 * n > (len(PAPER_PARAMETERS) if model is None else default_count(model))


def calibration_pool(cell, scene: Scene, n: int, seed: int, cone_deg: float | None = None,
                     body_direction=None, max_rounds: int = 8):
    """n candidate configurations for a campaign (calib.selection.candidate_pool): inside the
    joint limits and away from singularities, and clear of the cell by `rows_screen`. Drawn in
    rounds of limits-only pools screened in one batch (most candidates fail the screen; one
    vectorised call is far cheaper than screening every IK branch); the survivors' shares per
    ball follow the screen. Raises PlanError when `max_rounds` rounds find fewer than n."""
    import math

    from calib.plan import PlanError
    from calib.selection import CandidatePool, candidate_pool, subpool

    rng = np.random.default_rng(seed)
    parts, have, rate, rejected = [], 0, 0.25, {}
    for k in range(max_rounds):
        if have >= n:
            break
        m = int(min(20_000, math.ceil(1.2 * (n - have) / rate) + 30))
        s = seed if k == 0 else int(rng.integers(2**31))
        drawn = candidate_pool(cell, m, seed=s, cone_deg=cone_deg, body_direction=body_direction)
        ok = rows_screen(scene, drawn.q, drawn.ball, cell.probe["max_step"])
        rate = max(float(ok.mean()), 0.02)
        for key, v in drawn.rejected.items():
            rejected[key] = rejected.get(key, 0) + v
        why = "collision at the probe pose, its probing corrections or the way up"
        rejected[why] = rejected.get(why, 0) + int((~ok).sum())
        parts.append(subpool(drawn, ok))
        have += int(ok.sum())
    if have < n:
        raise PlanError(f"only {have} collision-free candidates found in {max_rounds} rounds (asked for {n}); "
                        "try a smaller --pool, a larger cone or check the cell's geometry")
    keep = np.sort(rng.choice(have, n, replace=False))
    cat = lambda name: np.concatenate([getattr(p, name) for p in parts])  # noqa: E731
    return CandidatePool(ball=cat("ball")[keep], q=cat("q")[keep], T_world_tool=cat("T_world_tool")[keep],
                         conf=cat("conf")[keep], rejected=rejected)


def selected_calibration_draw(cell, scene: Scene, n: int, criterion: str, seed: int, pool: int | None = None,
                              cone_deg: float | None = None, body_direction=None, candidates=None) -> Plan:
    """n configurations selected by `criterion` (calib.selection) from a `calibration_pool`
    of `pool` candidates (default `calib.selection.default_pool_size(n)`; or the given
    `candidates`, such a pool drawn once for several plans); the selected ones pass the
    controller's retract point (calib.retract) and `rows_ok`'s swept moves, or are replaced."""
    from calib.selection import clearance_filter, combine_filters, default_pool_size, retract_filter, select_plan

    if candidates is None:
        candidates = calibration_pool(cell, scene, default_pool_size(n) if pool is None else pool, seed, cone_deg,
                                      body_direction)
    final = combine_filters(retract_filter, clearance_filter(scene, cell.probe["max_step"]))
    return select_plan(cell, candidates, n, criterion, seed=seed, final_check=final, max_rounds=40)


def safe_calibration_plan(cell, scene: Scene | None = None, reference_every: int | None = None,
                          drawn: Plan | None = None, select: str | None = None, n: int | None = None,
                          pool: int | None = None, per_ball: int | None = None, seed: int | None = None,
                          cone_deg: float | None = None, body_direction=None) -> CampaignPlan:
    """The calibration plan of a campaign (docs/conventions.md §6.4, §11): configurations
    chosen by `select` (`plan_select`; default `target`): n (default N balls × per_ball) selected from
    a collision-free candidate pool (`selected_calibration_draw`), or, for `random` (and, when
    no criterion was asked for, for plans of fewer than DEFAULT_SELECT_MIN), drawn by
    `calibration_plan(cell, accept=acceptor(...))` per ball; ordered and routed by
    `make_safe`, then the reference re-probes (`[plan] reference_every` unless given) with every
    move routed again. `drawn`: configurations chosen otherwise, ordered and routed the same
    way. One function for `trical plan` and the demo, so both run the same campaign."""
    from calib.collision import scene_for_cell
    from calib.drift import reference_every as cell_reference_every, with_reference_rows
    from calib.plan import _check_seed, _setting, calibration_plan

    scene = scene_for_cell(cell) if scene is None else scene
    max_step = cell.probe["max_step"]
    if drawn is None:
        criterion = plan_select(cell, select)
        n_cal = int(n) if n is not None else cell.n_balls * int(_setting(cell, "per_ball", per_ball, 15))
        if select is None and "select" not in cell.plan and n_cal < DEFAULT_SELECT_MIN:
            criterion = "random"  # the default, on a small plan: drawn as asked (see DEFAULT_SELECT_MIN)
        if criterion == "random":
            if n is not None or pool is not None:
                from calib.errors import InputError
                raise InputError("--pool and -n belong to --select d-optimal/target (random plans take --per-ball)")
            drawn = calibration_plan(cell, per_ball=per_ball, seed=seed, cone_deg=cone_deg,
                                     body_direction=body_direction, accept=acceptor(scene, max_step))
        else:
            if not selectable(n_cal, cell.model):
                from calib.errors import InputError
                from calib.paramset import default_count

                P = default_count(cell.model)
                raise InputError(f"--select {criterion}: {P} parameters need at least "
                                 f"{P // 3 + 1} measurements; asked for {n_cal}")
            seed = _check_seed(int(_setting(cell, "seed", seed, 0)))
            drawn = selected_calibration_draw(cell, scene, n_cal, criterion, seed, pool, cone_deg, body_direction)
    safe = make_safe(scene, drawn, max_step)
    plan, dropped = safe.plan, ()
    every = cell_reference_every(cell) if reference_every is None else reference_every
    if every:
        # the reference rows go into the tour's order; then every move is routed again
        ref = with_reference_rows(plan, every)
        routed = make_safe(scene, ref, max_step, order=False)
        dropped = tuple(routed.dropped)
        plan = replace(routed.plan, config=np.array([int(c) for c in ref.config if int(c) not in set(dropped)]))
    return CampaignPlan(plan, safe, dropped)


@dataclass(frozen=True)
class PlanCheck:
    """Per row: the probe pose's smallest clearance and its bodies; per move: `MoveCheck`s."""

    config: np.ndarray
    pose_clearance: np.ndarray
    pose_bodies: list[tuple[str, str]]
    moves: list[MoveCheck]
    required: float
    margin: float = 0.0  # [geometry] model_margin: what the planner keeps on top of `required`
    via_counts: tuple[int, ...] = ()  # per row, its via-points (TriCal.mod follows MAX_VIA at most)

    @property
    def violations(self) -> list[str]:
        """One line per row or move below the required clearance."""
        out = [f"config {c}: probe pose clearance {d:.1f} mm < {self.required:g} mm ({a} – {b})"
               for c, d, (a, b) in zip(self.config, self.pose_clearance, self.pose_bodies) if d < self.required]
        out += [f"config {m.config}: {m.kind} ({m.instruction}) clearance {m.clearance:.1f} mm < {self.required:g} mm "
                f"at {100 * m.fraction:.0f} % ({m.bodies[0]} – {m.bodies[1]})"
                for m in self.moves if m.clearance < self.required or "no IK" in m.kind]
        out += [f"config {c}: {n} via-points, more than TriCal.mod follows (trMaxVia {MAX_VIA})"
                for c, n in zip(self.config, self.via_counts) if n > MAX_VIA]
        return out


def check_plan(scene: Scene, plan: Plan, max_step: float, start: np.ndarray | None = None) -> PlanCheck:
    """The clearance of every configuration and every move of the campaign the plan makes
    (kind "repeatability": TriCalRepeat's moves, calib.repeatroute.repeat_moves; a row without
    via-points goes straight to the start pose `start` (deg), the cell's trRepeatStart: pass
    calib.repeatroute.cell_start_pose(cell).q; None: `start_pose` of the scene, the default
    where clear, else the automatic pose)."""
    via = list(plan.via) if plan.via is not None else [np.zeros((0, 6))] * len(plan)
    c = clearances(scene, plan.q, plan.ball)
    names = scene.pair_names
    if plan.kind == "repeatability":
        from calib.repeatability import split_config
        from calib.repeatroute import repeat_moves, start_pose

        q_start = start_pose(scene).q if start is None else np.asarray(start, dtype=float)
        # no via-points: TriCalRepeat goes straight to its start pose
        via = [v if len(v) else q_start[None] for v in via]
        direction = np.array([split_config(cfg)[1] for cfg in plan.config])
        moves = check_moves(scene, repeat_moves(scene, plan.q, plan.ball, direction, via, max_step, plan.config))
    else:
        camp = Campaign(plan.config, plan.ball, plan.q, via)
        moves = check_moves(scene, campaign_moves(scene, camp, max_step))
    return PlanCheck(plan.config, c.min, [names[k] for k in c.pair], moves, scene.geometry.clearance,
                     scene.geometry.model_margin, tuple(len(v) for v in via))


# -- reports and the dry-run module ------------------------------------------------------------
def format_check(check: PlanCheck) -> str:
    """The check as text: one line per configuration (pose and its worst move), then a summary."""
    worst: dict[int, MoveCheck] = {}
    for m in check.moves:
        if m.config not in worst or m.clearance < worst[m.config].clearance:
            worst[m.config] = m
    lines = [f"{'config':>6} {'pose mm':>8}  {'bodies':<28} {'worst move':<28} {'mm':>7}  bodies"]
    for c, d, (a, b) in zip(check.config, check.pose_clearance, check.pose_bodies):
        m = worst.get(int(c))
        mv = f"{m.kind} {100 * m.fraction:.0f} %" if m else "-"
        lines.append(f"{int(c):>6} {d:>8.1f}  {a + ' – ' + b:<28} {mv:<28} "
                     f"{(m.clearance if m else float('nan')):>7.1f}  {m.bodies[0] + ' – ' + m.bodies[1] if m else ''}")
    all_d = [m.clearance for m in check.moves] + list(check.pose_clearance)
    lines.append(f"{len(check.config)} configurations, {len(check.moves)} moves; smallest clearance "
                 f"{min(all_d):.1f} mm (required {check.required:g} mm, [geometry] clearance; "
                 f"trical plan itself plans with {check.margin:g} mm more, [geometry] model_margin)")
    return "\n".join(lines)


def plan_check_module(scene: Scene, plan: Plan, retract_mm: float | None = None) -> str:
    """RAPID module PlanCheck: the campaign's moves without measuring (no READ, no corrections):
    per row the via-points (MoveAbsJ), the retract point, the probe joints, and the retract
    along the body (MoveL, like TriCal.mod's trBack). Needs TriCalData.mod (tTriCal, wobjBalls)."""
    from calib.motion import RETRACT_MM
    from calib.rapid_data import fmt_jointtarget as _jt

    st = stops(scene, plan.q, plan.ball)
    s = (RETRACT_MM if retract_mm is None else retract_mm) / np.sqrt(3.0)
    via = list(plan.via) if plan.via is not None else [np.zeros((0, 6))] * len(plan)
    out = ["MODULE PlanCheck",
           "  ! Dry run of a TriCal plan, written by `trical plan --rapid` (docs/conventions.md §11):",
           "  ! exactly the campaign's moves, without measuring. Run at low speed (or in RobotStudio",
           "  ! with collision detection) before the first campaign. Needs TriCalData.mod.",
           "  PERS speeddata pcTravelSpeed:=[200,100,200,15];",
           "  PERS speeddata pcProbeSpeed:=[10,20,200,15];",
           "",
           "  PROC PlanCheck()"]
    for k in range(len(plan)):
        cfg, b = int(plan.config[k]), int(plan.ball[k])
        out.append(f"    ! config {cfg}, ball {b}")
        for v in via[k]:
            out.append(f"    MoveAbsJ {_jt(v)},pcTravelSpeed,fine,tTriCal\\WObj:=wobjBalls;")
        if b > 0:
            out.append(f"    MoveAbsJ {_jt(st.retract[k])},pcTravelSpeed,fine,tTriCal\\WObj:=wobjBalls;")
            out.append(f"    MoveAbsJ {_jt(plan.q[k])},pcProbeSpeed,fine,tTriCal\\WObj:=wobjBalls;")
            out.append(f"    MoveL RelTool(CRobT(\\Tool:=tTriCal\\WObj:=wobjBalls),{-s:.4f},{-s:.4f},{-s:.4f}),"
                       "pcProbeSpeed,fine,tTriCal\\WObj:=wobjBalls;")
        else:
            out.append(f"    MoveAbsJ {_jt(plan.q[k])},pcTravelSpeed,fine,tTriCal\\WObj:=wobjBalls;")
    out += [f'    TPWrite "PlanCheck: {len(plan)} configurations visited";', "  ENDPROC", "ENDMODULE", ""]
    return "\n".join(out)
