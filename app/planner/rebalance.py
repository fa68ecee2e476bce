"""Idle UAVs take work off the longest route when that shortens the makespan (a post-pass on first plans).

The seed's makespan cap and OR-Tools' polish minimise route length under the cap, so a UAV can stay
at home although it could shorten the makespan. Here the UAVs idle in the plan are receivers: step
by step, the contiguous stretch of the longest route whose move to a receiver (in order or reversed,
at its cheapest position; an idle receiver flies it out from its own start and back to its own home)
gives the lowest makespan moves there, if the longest route gets shorter by ``MIN_GAIN_S``, the
makespan does not grow and both routes keep their energy reserve and duration limit. With several
routes near the makespan (a cap makes them so), one move barely lowers it; the sequence takes work off
each in turn. ``mode`` picks the step the plan keeps (the start counts as one): ``makespan`` the
shortest makespan (then the shortest route; the default), ``objective`` the lowest route + w_m · makespan.
Times are flown times: every leg of a route is timed on the smoothed polyline the UAV flies
(:func:`app.planner.routes.flown_leg` through the flight model, corners included), plus take-off and
landing; only a leg no route holds yet is ranked on the allocation's estimate (:mod:`app.planner.legtime`)
and timed as flown once a move puts it in a route. So the makespan compared is the flown one.
Only tasks in no precedence or coupling relation move (their timing across routes is the solver's).
After the moves in ``makespan`` mode (also where no UAV is idle), :func:`app.planner.relocation.shorten_routes`
wins back route: single tasks relocate to their cheapest position wherever the total route falls and no
route's flown end passes the makespan.
"""

from __future__ import annotations

import numpy as np

from app.domain import flight
from app.domain.energy import route_overhead, starts_airborne
from app.planner.feasibility import Feasibility
from app.planner.legtime import time_matrix
from app.planner.relocation import shorten_routes
from app.planner.routes import flown_leg
from app.planner.warmstart import free_tasks

ENERGY_MARGIN = 1e-4  # battery fraction, as cheapest insertion keeps
MIN_GAIN_S = 0.5  # a move must shorten the longest route by at least this [s]


def use_idle_uavs(feas: Feasibility, routes: dict[str, list[str]], *, mode: str, weight_makespan: float,
                  weight_route: float, max_route_duration_s: float) -> tuple[dict[str, list[str]], int]:
    """(routes, moves kept): ``routes`` with stretches of the longest routes moved to the UAVs idle in
    them (see the module doc); the input is not modified."""
    problem = feas.problem
    model = problem.energy_model
    routes = {u: list(r) for u, r in routes.items()}
    vehicles = [problem.fleet.get(u) for u in routes]
    receivers = [u for u in vehicles if not routes[u.id]]
    if mode == "off" or len(vehicles) < 2 or not any(routes.values()) or (not receivers and mode != "makespan"):
        return routes, 0
    movable = set(free_tasks(feas))
    task_ids = sorted({t for r in routes.values() for t in r})
    keys = [("task", t) for t in task_ids] + [("start", u.id) for u in vehicles] + [("home", u.id) for u in vehicles]
    pos = {k: i for i, k in enumerate(keys)}
    dist = feas.distance_matrix(keys)
    by_profile: dict[tuple, np.ndarray] = {}
    leg_s: dict[str, np.ndarray] = {}
    for uav in vehicles:
        key = (uav.speed_mps, model.profile(uav))
        if key not in by_profile:
            # take-off and landing are the context's overhead
            by_profile[key] = time_matrix(feas, uav, keys, dist, overheads=False)
        leg_s[uav.id] = by_profile[key]
    flown: dict[tuple, set[tuple[int, int]]] = {k: set() for k in by_profile}

    def fly(state: dict[str, list[str]]) -> None:
        """Route legs of ``state`` timed as flown (the smoothed polyline through the flight model) in place
        of the matrix estimate, so the makespan this pass compares is the flown one wherever it can be."""
        for uav in vehicles:
            if not state.get(uav.id):
                continue
            key, nodes = (uav.speed_mps, model.profile(uav)), [("start", uav.id), *(("task", t) for t in state[uav.id]),
                                                              ("home", uav.id)]
            for a, b in zip(nodes, nodes[1:]):
                ij = (pos[a], pos[b])
                if ij not in flown[key]:
                    by_profile[key][ij] = flight.leg_time(model.profile(uav), flown_leg(feas, a, b))
                    flown[key].add(ij)

    fly(routes)
    ctx = _Context(feas, dist, leg_s, np.array([problem.task(t).service_time_s for t in task_ids]),
                   {u.id: np.array([model.task_energy(u, problem.task(t)) for t in task_ids]) for u in vehicles},
                   {u.id: route_overhead(model, u, airborne=starts_airborne(u, problem.mission_time_s))[0] for u in vehicles},
                   {u.id: u.battery - problem.fleet.reserve_of(u) - ENERGY_MARGIN for u in vehicles},
                   movable, max_route_duration_s, pos)

    def score(state: dict[str, list[str]]) -> tuple[float, ...]:
        span = max(ctx.duration(u, r) for u, r in state.items())
        length = sum(ctx.length(u, r) for u, r in state.items() if r)
        if mode == "objective":
            return (weight_route * length + weight_makespan * span,)
        return (round(span, 1), length)

    best_routes, best_score, kept = {u: list(r) for u, r in routes.items()}, score(routes), 0
    for step in range(1, MAX_STEPS_PER_UAV * len(vehicles) + 1):
        spans = {u: ctx.duration(u, r) for u, r in routes.items()}
        donor = max(spans, key=lambda u: (spans[u], u))
        move = _best_move(ctx, routes, spans, donor, receivers)
        if move is None:
            break
        _, receiver, i, j, reverse, at = move
        stretch = routes[donor][i:j]
        routes[donor] = routes[donor][:i] + routes[donor][j:]
        routes[receiver.id][at:at] = stretch[::-1] if reverse else stretch
        fly(routes)
        now = score(routes)
        if now < best_score:
            best_routes, best_score, kept = {u: list(r) for u, r in routes.items()}, now, step
        elif step - kept >= PATIENCE_STEPS:
            break  # this many moves since the last better step: the rest of the sequence rarely pays
    if mode == "makespan":
        # the moves spent route on makespan (and the allocation capped it on estimated leg times): win
        # back what route the flown makespan allows, without giving any of it back
        fly(best_routes)
        best_routes = shorten_routes(ctx, best_routes, vehicles, fly)
    return best_routes, kept


MAX_STRETCH = 12  # tasks in a stretch moved into a route that already has work
MAX_STEPS_PER_UAV = 4  # the sequence ends after this many moves per UAV at the latest
PATIENCE_STEPS = 6


class _Context:
    """Matrices and budgets of one rebalance: distances [m], leg times [s] per UAV, service time and energy."""

    def __init__(self, feas, dist, leg_s, service_s, service_e, overhead, budget, movable, max_route_duration_s, pos):
        self.feas, self.dist, self.leg_s, self.service_s, self.service_e = feas, dist, leg_s, service_s, service_e
        self.overhead, self.budget, self.movable, self.max_s, self.pos = overhead, budget, movable, max_route_duration_s, pos
        self.model = feas.problem.energy_model

    def nodes(self, uav_id: str, order: list[str]) -> np.ndarray:
        return np.array([self.pos[("start", uav_id)], *(self.pos[("task", t)] for t in order), self.pos[("home", uav_id)]])

    def duration(self, uav_id: str, order: list[str]) -> float:
        """Route time [s] with take-off and landing; 0 for a UAV that stays on the ground."""
        if not order:
            return 0.0
        n = self.nodes(uav_id, order)
        return float(self.leg_s[uav_id][n[:-1], n[1:]].sum() + self.service_s[n[1:-1]].sum()) + self.overhead[uav_id]

    def length(self, uav_id: str, order: list[str]) -> float:
        n = self.nodes(uav_id, order)
        return float(self.dist[n[:-1], n[1:]].sum())


def _best_move(ctx: _Context, routes, spans, donor: str, receivers):
    """(score, receiver, i, j, reversed, position) of the best stretch ``routes[donor][i:j]`` to move, or None."""
    problem = ctx.feas.problem
    order = routes[donor]
    n = len(order)
    if n < 2:
        return None
    uav_a = problem.fleet.get(donor)
    dist, leg_a = ctx.dist, ctx.leg_s[donor]
    nodes = ctx.nodes(donor, order)
    p_len = np.concatenate([[0.0], np.cumsum(dist[nodes[:-1], nodes[1:]])])  # p[k]: start -> node k
    p_t = np.concatenate([[0.0], np.cumsum(leg_a[nodes[:-1], nodes[1:]])])
    task_idx = nodes[1:-1]
    s_serv = np.concatenate([[0.0], np.cumsum(ctx.service_s[task_idx])])
    e_serv_a = np.concatenate([[0.0], np.cumsum(ctx.service_e[donor][task_idx])])
    i, j = np.triu_indices(n + 1, k=1)  # stretch order[i:j] = route nodes i+1 .. j
    part = (j - i) < n  # the donor keeps some work
    i, j = i[part], j[part]
    len_a = p_len[i] + dist[nodes[i], nodes[j + 1]] + (p_len[n + 1] - p_len[j + 1])
    t_a = p_t[i] + leg_a[nodes[i], nodes[j + 1]] + (p_t[n + 1] - p_t[j + 1]) + s_serv[n] - (s_serv[j] - s_serv[i])
    dur_a = t_a + ctx.overhead[donor]
    energy_a = ctx.model.travel_energy(uav_a, np.where(np.isfinite(len_a), len_a, 0.0)) + e_serv_a[n] - (e_serv_a[j] - e_serv_a[i])
    frozen_p = np.concatenate([[0], np.cumsum([t not in ctx.movable for t in order])])
    ok_a = (np.isfinite(len_a) & (energy_a <= ctx.budget[donor] + 1e-12) & (t_a <= ctx.max_s - 1.0)
            & (dur_a <= spans[donor] - MIN_GAIN_S) & (frozen_p[j] == frozen_p[i]))
    if not ok_a.any():
        return None
    i, j, len_a, dur_a = i[ok_a], j[ok_a], len_a[ok_a], dur_a[ok_a]
    seg_s = s_serv[j] - s_serv[i]
    first, last = nodes[i + 1], nodes[j]
    best = None
    for uav in receivers:
        if uav.id == donor:
            continue
        allowed_p = np.concatenate([[0], np.cumsum([not ctx.feas.feasible(uav.id, t) for t in order])])
        ok = allowed_p[j] == allowed_p[i]
        if not ok.any():
            continue
        others = max((s for u, s in spans.items() if u not in (donor, uav.id)), default=0.0)
        leg_b = ctx.leg_s[uav.id]
        rb = ctx.nodes(uav.id, routes[uav.id])
        m = len(rb) - 1  # insertion positions: between rb[p] and rb[p + 1]
        base_len = ctx.length(uav.id, routes[uav.id])
        base_t = ctx.duration(uav.id, routes[uav.id]) - (ctx.overhead[uav.id] if routes[uav.id] else 0.0)
        base_e = ctx.model.travel_energy(uav, base_len) + float(ctx.service_e[uav.id][rb[1:-1]].sum())
        e_serv_b = np.concatenate([[0.0], np.cumsum(ctx.service_e[uav.id][task_idx])])
        seg_e = e_serv_b[j] - e_serv_b[i]
        if ctx.duration(uav.id, routes[uav.id]) >= spans[donor] - MIN_GAIN_S:
            continue  # no slack: anything it takes makes it the longest route
        short = ok & ((j - i <= MAX_STRETCH) | (not routes[uav.id]))  # an idle UAV may take a long stretch
        if not short.any():
            continue
        for reverse in (False, True):
            steps_l = dist[nodes[1:], nodes[:-1]] if reverse else dist[nodes[:-1], nodes[1:]]
            steps_t = leg_b[nodes[1:], nodes[:-1]] if reverse else leg_b[nodes[:-1], nodes[1:]]
            pl, pt = np.concatenate([[0.0], np.cumsum(steps_l)]), np.concatenate([[0.0], np.cumsum(steps_t)])
            inner_l, inner_t = pl[j] - pl[i + 1], pt[j] - pt[i + 1]
            a, b = (last, first) if reverse else (first, last)
            u, v = rb[:-1], rb[1:]  # (m,) legs of the receiver
            add_l = dist[u[None, :], a[:, None]] + inner_l[:, None] + dist[b[:, None], v[None, :]] - dist[u, v][None, :]
            add_t = leg_b[u[None, :], a[:, None]] + inner_t[:, None] + leg_b[b[:, None], v[None, :]] - leg_b[u, v][None, :]
            t_b = base_t + add_t + seg_s[:, None]
            dur_b = t_b + ctx.overhead[uav.id]
            energy_b = base_e + ctx.model.travel_energy(uav, np.where(np.isfinite(add_l), add_l, 0.0)) + seg_e[:, None]
            good = (short[:, None] & np.isfinite(add_l) & (energy_b <= ctx.budget[uav.id] + 1e-12)
                    & (t_b <= ctx.max_s - 1.0))
            span = np.maximum(np.maximum(dur_a[:, None], dur_b), others)
            good &= span <= spans[donor] + 1e-9  # the makespan does not grow
            if not good.any():
                continue
            extra = len_a[:, None] + add_l - p_len[n + 1]
            # route paid per second the longest route sheds: cheap moves first, so a stretch goes to the
            # receiver nearest it rather than wherever the makespan falls most
            gain = spans[donor] - np.maximum(dur_a[:, None], dur_b)
            score = np.where(good, np.maximum(extra, 0.0) / np.maximum(gain, MIN_GAIN_S), np.inf)
            flat = int(np.lexsort((extra.ravel(), score.ravel()))[0])
            k, p = divmod(flat, m)
            cand = (float(score[k, p]), float(extra[k, p]))
            if best is None or cand < best[0]:
                best = (cand, uav, int(i[k]), int(j[k]), reverse, p)
    return best
