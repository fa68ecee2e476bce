"""Leg times the allocation plans with, from the flight model (:mod:`app.domain.flight`).

The flown leg is the smoothed grid path, a stop-to-stop move that slows at every corner to the corner
speed its turn allows. Smoothing every pair of a large instance costs ~1.6 ms per leg, so the allocation
cannot see the flown polylines; it has each leg's planned length ``L`` and the chord ``E`` between its
ends. A rest-to-rest move of ``L`` (what the time matrices held before) flies no corner at all and
planned routes 20-30 % short of the flown ones (city scene: 263 s planned, 375 s flown). Here a leg is
timed as the flight model flies its *one-corner equivalent*: two straight halves of ``L / 2`` meeting
at the corner whose turn ``2 acos(E / L)`` gives exactly that length over that chord. A straight leg
(L = E) keeps the rest-to-rest time; a detour pays the deceleration to, and acceleration from, the
corner speed of its turn. The function is tabulated per flight profile with :func:`flight.leg_time`
itself (beyond the length at which both halves reach cruise it grows by exactly 1 / cruise per metre)
and interpolated on whole matrices. Legs out of a UAV's start add its take-off (unless airborne) and
legs into a home add the landing, as :func:`app.planner.routes.compute_schedule` flies them.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from app.domain import flight
from app.domain.energy import starts_airborne
from app.domain.flight import FlightProfile

#: table resolution: lengths and turns on square-root scales (dense where the time bends most)
N_LENGTH, N_TURN = 48, 32


#: tables kept per process (13 KB each). A mission's replans find its UAVs' tables here: with 32, other
#: missions' profiles evicted them (robustness bench: 8 % of replans rebuilt one, 0.15 s each, the p95)
TABLE_CACHE = 1024


def _table(profile: FlightProfile) -> tuple[float, np.ndarray]:
    """(saturation length [m], (N_LENGTH + 1, N_TURN + 1) leg times [s]) of the one-corner leg."""
    # a horizontal leg's time depends on these four only (flight.leg_moves on points at one altitude)
    return _table_of(profile.cruise_mps, profile.accel_mps2, profile.jerk_mps3, profile.acceptance_m)


@lru_cache(maxsize=TABLE_CACHE)
def _table_of(vmax: float, a: float, j: float, acceptance_m: float) -> tuple[float, np.ndarray]:
    profile = FlightProfile(vmax, 0.0, a, j, math.inf, math.inf, math.inf, 0.0, math.inf, acceptance_m,
                            0.0, 0.0, 0.0, 0.0, 0.0)
    # from here on each half holds a full ramp up to cruise and a full ramp down to a stop
    saturated = 4.0 * flight.ramp_distance(0.0, vmax, a, j) + 1.0
    times = np.empty((N_LENGTH + 1, N_TURN + 1))
    for p in range(N_LENGTH + 1):
        length = saturated * (p / N_LENGTH) ** 2
        for q in range(N_TURN + 1):
            turn = math.pi * (q / N_TURN) ** 2
            half = length / 2
            # apex of the isosceles path: the halves deviate by turn / 2 from the chord
            chord = length * math.cos(turn / 2)
            apex = (chord / 2, half * math.sin(turn / 2))
            points = [(0.0, 0.0), apex, (chord, 0.0)] if 0 < q and length > 0 else [(0.0, 0.0), (length, 0.0)]
            times[p, q] = flight.leg_time(profile, points)
    times.flags.writeable = False  # shared by every caller
    return saturated, times


def warm(profiles) -> None:
    """Build the tables of these flight profiles now (about 0.15 s each, once per process). The service plans
    a mission in a worker process but replans it in its own, so a mission about to fly builds them before
    its first event instead of inside that event's replan."""
    for profile in profiles:
        if not (math.isinf(profile.accel_mps2) or math.isinf(profile.cruise_mps)):
            _table(profile)


def leg_seconds(profile: FlightProfile, length, chord):
    """Flight-model time [s] of legs of planned ``length`` [m] between ends ``chord`` [m] apart, flown
    as their one-corner equivalent (module doc); numpy arrays broadcast, inf stays inf."""
    length = np.asarray(length, dtype=float)
    if math.isinf(profile.accel_mps2) or math.isinf(profile.cruise_mps):
        return length / profile.cruise_mps  # the idealised model: no ramps, no corner slows it
    finite = np.isfinite(length)
    L = np.where(finite, np.maximum(length, 0.0), 0.0)
    E = np.clip(np.asarray(chord, dtype=float), 0.0, None)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(L > 1e-9, np.minimum(E / np.where(L > 1e-9, L, 1.0), 1.0), 1.0)
    turn = 2.0 * np.arccos(ratio)
    saturated, times = _table(profile)
    x = np.sqrt(np.minimum(L, saturated) / saturated) * N_LENGTH
    y = np.sqrt(turn / math.pi) * N_TURN
    x0 = np.minimum(np.floor(x).astype(int), N_LENGTH - 1)
    y0 = np.minimum(np.floor(y).astype(int), N_TURN - 1)
    fx, fy = x - x0, y - y0
    t = ((1 - fx) * (1 - fy) * times[x0, y0] + fx * (1 - fy) * times[x0 + 1, y0]
         + (1 - fx) * fy * times[x0, y0 + 1] + fx * fy * times[x0 + 1, y0 + 1])
    t = t + np.maximum(L - saturated, 0.0) / profile.cruise_mps
    out = np.where(finite, t, np.inf)
    return out if out.ndim else float(out)


def time_matrix(feas, uav, keys: list[tuple[str, str]], dist: np.ndarray, *, overheads: bool = True) -> np.ndarray:
    """(n, n) flight time [s] of every leg between ``keys`` for ``uav``'s profile, given their planned
    lengths ``dist``: :func:`leg_seconds` on the anchors' chords, plus (``overheads``) the take-off of the
    start's UAV on legs out of a start and the landing on legs into a home."""
    problem = feas.problem
    model = problem.energy_model
    profile = model.profile(uav)
    if getattr(model, "is_linear", lambda: False)():
        out = np.asarray(model.travel_time(uav, np.where(np.isfinite(dist), dist, 0.0)), dtype=float)
        out = np.where(np.isfinite(dist), out, np.inf)
        chord = None
    else:
        anchors = [feas._anchor(k) for k in keys]
        xy = np.array([a.point if a is not None else (np.nan, np.nan) for a in anchors], dtype=float).reshape(len(keys), 2)
        chord = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
        out = leg_seconds(profile, dist, np.where(np.isfinite(chord), chord, 0.0))
    if overheads:
        out = np.array(out, dtype=float)
        for i, (kind, ident) in enumerate(keys):
            if kind == "start":
                owner = problem.fleet.get(ident)
                if not starts_airborne(owner, problem.mission_time_s):
                    out[i, :] += flight.takeoff_time(model.profile(owner))
            elif kind == "home":
                out[:, i] += flight.landing_time(model.profile(problem.fleet.get(ident)))
    return out
