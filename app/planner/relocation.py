"""Route won back at the flown makespan: single tasks relocate to their cheapest position (the last step
of the idle-UAV pass in ``makespan`` mode, :mod:`app.planner.rebalance`).

A task moves, within or between routes, wherever the total route length falls and no changed route's
flown end passes the plan's flown makespan. The search (:meth:`_Relocation.candidates`) ranks every
position on the current leg times; the check (:meth:`_Relocation.check`) keeps energy with reserve,
the duration limit and the makespan, first on those times, then on the new legs as flown.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from app.domain import flight
from app.domain.energy import route_overhead, starts_airborne
from app.planner.routes import wait_inputs, wait_schedule

if TYPE_CHECKING:
    from app.planner.rebalance import _Context

MAX_SWEEPS = 8  # relocation sweeps over all tasks at most
MIN_SAVING_M = 0.5  # a relocation must shorten the total route by at least this [m]
CAP_MARGIN_S = 0.05  # a route that takes a task ends this much before the makespan at least [s]


def shorten_routes(ctx: _Context, routes: dict[str, list[str]], vehicles, fly) -> dict[str, list[str]]:
    """``routes`` with single tasks relocated (within or between routes, to their cheapest position)
    wherever the total route length falls and no route's flown end passes the plan's flown makespan.

    Only a task the idle-UAV pass may move moves, and it goes in only after the last task of its new
    route that has a precedence or coupling relation: no related task starts later, so no other route
    waits longer and the makespan cannot grow through waits. A removal ahead of a related task may
    lengthen that task's wait by what it saves, so the donor's end is then bounded by its old one.
    Each candidate is ranked on the current leg times; the one kept is timed as flown (``fly``) and
    undone if its flown time breaks the makespan or the duration limit. Deterministic: fixed sweeps
    in task order, no clock."""
    routes = {u: list(r) for u, r in routes.items()}
    ends = _flown_ends(ctx, routes)  # absolute end [s] of every flying route, waits included
    if not ends:
        return routes
    run = _Relocation(ctx, routes, ends, vehicles, fly)
    for _ in range(MAX_SWEEPS):
        if not run.sweep():
            break
    return run.routes


@dataclass(frozen=True)
class _Removal:
    """Task ``task`` taken out of its route ``owner`` (at index ``k``, between nodes ``prev`` and ``nxt``)."""

    task: str
    owner: str
    col: int  # the task's node in the matrices
    prev: int
    nxt: int
    saving: float  # route length [m] its removal saves
    tail: bool  # no related task after it: the donor's end falls with it
    reduced: list[str]  # the owner's route without it


@dataclass(frozen=True)
class _Bound:
    """A route's flown end [s] and waits [s] once a move is made."""

    end: float
    wait: float


class _Relocation:
    """The state of one :func:`shorten_routes` run: routes, flown ends and waits, per-route sums and
    every leg a task may go into."""

    def __init__(self, ctx: _Context, routes: dict[str, list[str]], ends: dict[str, float], vehicles, fly) -> None:
        problem = ctx.feas.problem
        model = ctx.model
        self.ctx, self.routes, self.ends, self.fly = ctx, routes, ends, fly
        # the schedule rounds every start and end up to the millisecond: a margin for the tasks added
        self.cap = max(ends.values()) - CAP_MARGIN_S
        self.waits = {u: ends[u] - _begin(ctx, u) - ctx.duration(u, r) for u, r in routes.items() if r}
        self.hover = {u.id: model.profile(u).hover_energy_per_s for u in vehicles}
        self.overhead_e = {u.id: route_overhead(model, u, airborne=starts_airborne(u, problem.mission_time_s))[1]
                           for u in vehicles}
        self.by_id = {u.id: u for u in vehicles}
        self.ids = [u.id for u in vehicles]
        self._sums: dict[str, tuple] = {}  # per route: (nodes, length [m], wait-free duration [s], service energy)
        self.task_order = sorted(t for r in routes.values() for t in r if t in ctx.movable)
        self.owner = {t: u for u, r in routes.items() for t in r}
        self.col = {t: ctx.pos[("task", t)] for t in self.task_order}
        self.allowed = np.array([[ctx.feas.feasible(b, t) for t in self.task_order] for b in self.ids], dtype=bool)
        self.tcol = {t: k for k, t in enumerate(self.task_order)}
        self._refresh_legs()

    # --- per-route sums and bounds -----------------------------------------------------------------

    def first_free(self, order: list[str]) -> int:
        """Index after the last task of ``order`` that may not move: insertions go at or after it."""
        fixed = [k for k, t in enumerate(order) if t not in self.ctx.movable]
        return fixed[-1] + 1 if fixed else 0

    def sums(self, u: str) -> tuple:
        """(nodes, length [m], wait-free duration [s], service energy) of route ``u``, cached until it changes."""
        if u not in self._sums:
            ctx = self.ctx
            n = ctx.nodes(u, self.routes[u])
            self._sums[u] = (n, float(ctx.dist[n[:-1], n[1:]].sum()), ctx.duration(u, self.routes[u]),
                             float(ctx.service_e[u][n[1:-1]].sum()))
        return self._sums[u]

    def fits(self, u: str, dur: float, length: float, serv_e: float, keeps_end: bool) -> _Bound | None:
        """The bound of ``u`` on a route of wait-free ``dur`` if it fits, else None: its waits stay (nothing
        related moved ahead of them), or (``keeps_end``) its old end holds and the waits absorb the saving."""
        ctx, ends, waits = self.ctx, self.ends, self.waits
        end, wait = (ends[u], ends[u] - _begin(ctx, u) - dur) if keeps_end else (
            _begin(ctx, u) + dur + waits.get(u, 0.0), waits.get(u, 0.0))
        e = float(ctx.model.travel_energy(self.by_id[u], length)) + serv_e + self.overhead_e[u] + self.hover[u] * wait
        ok = (dur - ctx.overhead[u] <= ctx.max_s - 1.0 and (keeps_end or end <= self.cap)
              and e <= ctx.budget[u] + 1e-12)
        return _Bound(end, wait) if ok else None

    def _refresh_legs(self) -> None:
        """(from, to, route index, position) of every leg a task may go into: legs after the route's last
        related task, on routes that fly; and each leg's length."""
        us, vs, rs, ps = [], [], [], []
        for r, b in enumerate(self.ids):
            if not self.routes[b]:
                continue  # an idle UAV stays idle (the idle-UAV pass decided who flies)
            n, lo = self.sums(b)[0], self.first_free(self.routes[b])
            us.append(n[lo:-1])
            vs.append(n[lo + 1:])
            rs.append(np.full(len(n) - 1 - lo, r))
            ps.append(np.arange(lo, len(n) - 1))
        self.lu, self.lv, self.lr, self.lp = (np.concatenate(us), np.concatenate(vs), np.concatenate(rs),
                                              np.concatenate(ps))
        self.base_add = self.ctx.dist[self.lu, self.lv]

    # --- one sweep ---------------------------------------------------------------------------------

    def sweep(self) -> bool:
        """One pass over the movable tasks in sorted order; True if a task moved."""
        improved = False
        for t in self.task_order:
            removal = self.removal(t)
            if removal is None:
                continue
            for _, r, at, u, v in self.candidates(removal):
                kept = self.check(removal, r, at, u, v)
                if kept is not None:
                    self.apply(removal, self.ids[r], *kept)
                    improved = True
                    break
        return improved

    def removal(self, t: str) -> _Removal | None:
        """``t`` taken out of its route, if that saves at least ``MIN_SAVING_M`` and leaves the route some work."""
        a = self.owner[t]
        order = self.routes[a]
        k = order.index(t)
        if len(order) < 2:
            return None  # no UAV stops flying here (the idle-UAV pass decided who flies)
        na, d, ti = self.sums(a)[0], self.ctx.dist, self.col[t]
        prev, nxt = na[k], na[k + 2]
        saving = d[prev, ti] + d[ti, nxt] - d[prev, nxt]
        if not saving >= MIN_SAVING_M:
            return None
        return _Removal(t, a, ti, prev, nxt, saving, k >= self.first_free(order), order[:k] + order[k + 1:])

    def candidates(self, rem: _Removal) -> list[tuple]:
        """(−route saved [m], route index, position, from node, to node) of the cheapest position on every
        other eligible route, and (only for a task in its route's free tail) the cheapest one in its own
        route; best first."""
        d, ti = self.ctx.dist, rem.col
        ra = self.ids.index(rem.owner)
        add = d[self.lu, ti] + d[ti, self.lv] - self.base_add
        own = self.lr == ra
        # within its own route the legs next to it are gone and one joins its neighbours (below);
        # past related tasks, their waits would hide the saving, so it moves only in its tail
        ok = self.allowed[self.lr, self.tcol[rem.task]] & (rem.saving - add >= MIN_SAVING_M) & ~own
        cand = []
        hit = np.flatnonzero(ok)
        if hit.size:
            # the cheapest position on each receiving route
            lr = self.lr
            order_ = hit[np.lexsort((add[hit], lr[hit]))]
            first = np.concatenate([[True], lr[order_][1:] != lr[order_][:-1]])
            for h in order_[first]:
                cand.append((-(rem.saving - float(add[h])), int(lr[h]), int(self.lp[h]), int(self.lu[h]),
                             int(self.lv[h])))
        if rem.tail:
            nb = self.ctx.nodes(rem.owner, rem.reduced)
            lo = self.first_free(rem.reduced)
            u, v = nb[lo:-1], nb[lo + 1:]
            add_own = d[u, ti] + d[ti, v] - d[u, v]
            add_own = np.where(np.isfinite(add_own), add_own, np.inf)
            p = int(np.argmin(add_own))
            if rem.saving - add_own[p] >= MIN_SAVING_M:
                cand.append((-(rem.saving - float(add_own[p])), ra, lo + p, int(u[p]), int(v[p])))
        return sorted(cand)

    def check(self, rem: _Removal, r: int, at: int, u: int, v: int):
        """(new routes, bound of the donor, bound of the receiver) if ``rem.task`` inserted at position ``at``
        of route ``r`` (between nodes ``u`` and ``v``) keeps every bound, on the ranked leg times and then
        on its new legs as flown; None otherwise."""
        a, b = rem.owner, self.ids[r]
        order = rem.reduced if b == a else self.routes[b]
        order = order[:at] + [rem.task] + order[at:]
        trial = None
        for attempt in ("ranked", "flown"):
            if attempt == "flown":
                trial = {a: rem.reduced, b: order}
                self.fly(trial)  # the new legs as flown, in place of their estimates
            bounds = self._bounds(rem, b, u, v)
            if bounds is None:
                return None
        return trial, *bounds

    def _bounds(self, rem: _Removal, b: str, u: int, v: int) -> tuple[_Bound, _Bound] | None:
        """(donor's, receiver's) bound on the current leg times, or None if either breaks one."""
        ctx, d, ti, a = self.ctx, self.ctx.dist, rem.col, rem.owner
        _, len_a, dur_a, se_a = self.sums(a)
        la, lb = ctx.leg_s[a], ctx.leg_s[b]
        cut_s = la[rem.prev, ti] + la[ti, rem.nxt] - la[rem.prev, rem.nxt] + ctx.service_s[ti]
        add_s = lb[u, ti] + lb[ti, v] - lb[u, v] + ctx.service_s[ti]
        if b == a:
            gain_l = rem.saving - (d[u, ti] + d[ti, v] - d[u, v])
            bound = self.fits(b, dur_a - cut_s + add_s, len_a - gain_l, se_a, False)
            return None if bound is None else (bound, bound)
        _, len_b, dur_b, se_b = self.sums(b)
        bound_b = self.fits(b, dur_b + add_s, len_b + (d[u, ti] + d[ti, v] - d[u, v]), se_b + ctx.service_e[b][ti],
                            False)
        bound_a = self.fits(a, dur_a - cut_s, len_a - rem.saving, se_a - ctx.service_e[a][ti], not rem.tail)
        return None if bound_a is None or bound_b is None else (bound_a, bound_b)

    def apply(self, rem: _Removal, b: str, trial: dict[str, list[str]], bound_a: _Bound, bound_b: _Bound) -> None:
        a = rem.owner
        self.routes[a], self.routes[b] = trial[a], trial[b]
        self._sums.pop(a, None)
        self._sums.pop(b, None)
        self.owner[rem.task] = b
        self.ends[a], self.waits[a], self.ends[b], self.waits[b] = bound_a.end, bound_a.wait, bound_b.end, bound_b.wait
        self._refresh_legs()


def _begin(ctx: _Context, u: str) -> float:
    problem = ctx.feas.problem
    return problem.ready_s.get(u, problem.mission_time_s)


def _flown_ends(ctx: _Context, routes: dict[str, list[str]]) -> dict[str, float]:
    """Absolute end [s] of every flying route on the current leg times (the matrices, whose route legs
    :func:`app.planner.rebalance.use_idle_uavs` has timed as flown), precedence waits included: the
    plan's own schedule (:func:`app.planner.routes.wait_schedule`) on those leg times, without its
    rounding to the millisecond (``CAP_MARGIN_S`` covers that). Computed once per run: a move keeps every
    related task's start, so the ends it changes follow from its own route (``_Relocation.fits``)."""
    flying = {u: order for u, order in routes.items() if order}
    takeoff = {u: ctx.overhead[u] - flight.landing_time(ctx.model.profile(ctx.feas.problem.fleet.get(u))) for u in flying}
    legs = {}
    for u, order in flying.items():
        n = ctx.nodes(u, order)
        legs[u] = ctx.leg_s[u][n[:-1], n[1:]]
    preds, released = wait_inputs(ctx.feas, flying)
    times = wait_schedule(ctx.feas, flying, legs, {u: _begin(ctx, u) + takeoff[u] for u in flying}, preds, released)
    return {u: times[order[-1]][2] + legs[u][-1] + ctx.overhead[u] - takeoff[u] for u, order in flying.items()}
