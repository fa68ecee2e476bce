"""The flight model: how long a multirotor takes to fly a route, phase by phase, and what it spends.

One timeline serves the planner's schedule, the validator's energy and time checks and the emulator, so
what is planned, checked and flown agree. Phases: take-off (climb to the cruise altitude), legs between
stops (jerk- and acceleration-limited speed profile, with a corner speed at each pass-through waypoint
set by the turn angle and the acceptance radius), hover (service, waits) and landing (descent, then the
slow final descent, then disarm). Every task waypoint is a stop. Units: m, s, m/s, m/s^2, m/s^3; energy
is a battery fraction. Constants and their calibration: README "Flight model".
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

#: Multirotor defaults (ArduCopter 4.x parameter defaults, fitted to SITL: benchmarks/bench_flight.py).
MULTIROTOR = {
    "accel_mps2": 2.5,  # WPNAV_ACCEL
    "jerk_mps3": 1.0,  # WPNAV_JERK
    "climb_mps": 2.5,  # WPNAV_SPEED_UP
    "descent_mps": 1.5,  # WPNAV_SPEED_DN
    "land_mps": 0.5,  # LAND_SPEED, below land_slow_alt_m
    "land_slow_alt_m": 10.0,  # LAND_ALT_LOW
    "vertical_accel_mps2": 1.0,  # WPNAV_ACCEL_Z
    # Corner radius of pass-through waypoints (turns start this far before the corner); also the mission
    # items' acceptance radius. SITL fits 0.11 m (ArduCopter 4.6 nearly stops at each corner; WPNAV_RADIUS
    # 2 m plans 12 % short); 0.5 m is a radius a vehicle can meet and plans 5 % short.
    "acceptance_m": 0.5,
    "takeoff_extra_s": 2.5,  # arming to lift-off (spool-up), fitted
    "landing_extra_s": 1.75,  # touch-down to disarm, fitted
}


@dataclass(frozen=True)
class FlightProfile:
    """One vehicle's kinematic and energy constants (see :data:`MULTIROTOR`). ``math.inf`` limits make
    the corresponding phase instantaneous (the paper's idealised model)."""

    cruise_mps: float
    altitude_m: float
    accel_mps2: float
    jerk_mps3: float
    climb_mps: float
    descent_mps: float
    land_mps: float
    land_slow_alt_m: float
    vertical_accel_mps2: float
    acceptance_m: float
    takeoff_extra_s: float
    landing_extra_s: float
    energy_per_m: float  # horizontal flight [battery fraction / m]
    hover_energy_per_s: float  # hovering, climbing, descending, waiting [battery fraction / s]
    climb_energy_per_m: float  # on top of hover while climbing [battery fraction / m of height]

    @classmethod
    def ideal(cls, *, cruise_mps: float, energy_per_m: float, altitude_m: float = 0.0) -> FlightProfile:
        """Instant acceleration, no take-off or landing, free hover: travel time = length / speed."""
        inf = math.inf
        return cls(cruise_mps, altitude_m, inf, inf, inf, inf, inf, 0.0, inf, inf, 0.0, 0.0, energy_per_m, 0.0, 0.0)


# --- speed profiles ------------------------------------------------------------------------------


def ramp_time(dv: float, accel: float, jerk: float) -> float:
    """Time [s] to change speed by ``dv`` [m/s] with acceleration and jerk limits (S-curve)."""
    dv = abs(dv)
    if dv <= 0 or math.isinf(accel):
        return 0.0
    if math.isinf(jerk):
        return dv / accel
    if dv >= accel * accel / jerk:
        return dv / accel + accel / jerk
    return 2.0 * math.sqrt(dv / jerk)


def ramp_distance(v0: float, v1: float, accel: float, jerk: float) -> float:
    """Distance [m] covered while the speed goes from ``v0`` to ``v1`` (a symmetric ramp averages them)."""
    return 0.5 * (v0 + v1) * ramp_time(v1 - v0, accel, jerk)


def _ramp_slope(v0: float, v1: float, accel: float, jerk: float) -> float:
    """d ramp_distance(v0, v1) / d v1 for v1 >= v0."""
    dv = v1 - v0
    if dv <= 0:
        return 0.0 if math.isinf(jerk) else math.inf
    t = ramp_time(dv, accel, jerk)
    slope = 1 / accel if math.isinf(jerk) or dv >= accel * accel / jerk else 1 / math.sqrt(jerk * dv)
    return t / 2 + (v0 + v1) / 2 * slope


def _peak(need, v_in: float, v_out: float, lo: float, hi: float, length: float, accel: float, jerk: float) -> float:
    """The peak speed p in [lo, hi] with need(p) = length (need increasing): Newton's method kept inside
    a shrinking bracket, bisection where a step would leave it."""
    p = 0.5 * (lo + hi)
    for _ in range(40):
        f = need(p) - length
        if abs(f) < 1e-9:
            return p
        lo, hi = (p, hi) if f < 0 else (lo, p)
        slope = _ramp_slope(v_in, p, accel, jerk) + _ramp_slope(v_out, p, accel, jerk)
        step = p - f / slope if 0 < slope < math.inf else math.nan
        p = step if lo < step < hi else 0.5 * (lo + hi)
        if hi - lo < 1e-12:
            break
    return lo


@dataclass(frozen=True)
class Move:
    """A straight move of ``length`` [m] from ``v_in`` to ``v_out``, peaking at ``v_peak`` [m/s]:
    ramp up for ``t_up``, cruise for ``t_cruise``, ramp down for ``t_down`` [s]."""

    length: float
    v_in: float
    v_peak: float
    v_out: float
    t_up: float
    t_cruise: float
    t_down: float

    @property
    def duration(self) -> float:
        return self.t_up + self.t_cruise + self.t_down

    def distance_at(self, tau: float) -> float:
        """Distance [m] from the start after ``tau`` [s]; within a ramp the mean acceleration is used (the
        ends of every phase are exact)."""
        tau = min(max(tau, 0.0), self.duration)
        if math.isinf(self.v_peak):
            return self.length if tau > 0 else 0.0
        if tau <= self.t_up:
            acc = (self.v_peak - self.v_in) / self.t_up if self.t_up > 0 else 0.0
            return self.v_in * tau + 0.5 * acc * tau * tau
        up = 0.5 * (self.v_in + self.v_peak) * self.t_up
        if tau <= self.t_up + self.t_cruise:
            return up + self.v_peak * (tau - self.t_up)
        s = up + self.v_peak * self.t_cruise
        tau -= self.t_up + self.t_cruise
        dec = (self.v_peak - self.v_out) / self.t_down if self.t_down > 0 else 0.0
        return min(s + self.v_peak * tau - 0.5 * dec * tau * tau, self.length)


def straight_move(length: float, v_in: float, v_out: float, vmax: float, accel: float, jerk: float) -> Move:
    """The fastest move over ``length`` [m] that starts at ``v_in`` and ends at ``v_out`` (both reachable)."""
    if length <= 0:
        return Move(0.0, v_in, max(v_in, v_out), v_out, 0.0, 0.0, 0.0)
    if math.isinf(vmax):
        return Move(length, v_in, math.inf, v_out, 0.0, 0.0, 0.0)
    base = max(v_in, v_out)

    def need(peak: float) -> float:
        return ramp_distance(v_in, peak, accel, jerk) + ramp_distance(peak, v_out, accel, jerk)

    if v_in == v_out:  # symmetric (every stop-to-stop leg): half the length up, half down, in closed form
        peak = reachable_speed(length / 2, v_in, vmax, accel, jerk)
    elif need(vmax) <= length:
        peak = vmax
    else:
        peak = _peak(need, v_in, v_out, base, vmax, length, accel, jerk)
    t_up, t_down = ramp_time(peak - v_in, accel, jerk), ramp_time(peak - v_out, accel, jerk)
    cruise = max(length - need(peak), 0.0) / peak if peak > 0 else 0.0
    return Move(length, v_in, peak, v_out, t_up, cruise, t_down)


def reachable_speed(length: float, v0: float, vmax: float, accel: float, jerk: float) -> float:
    """Highest speed [m/s] reachable (or that can still be shed) from ``v0`` within ``length`` [m]: the
    closed-form inverse of :func:`ramp_distance` (a quadratic above the jerk knee, a cubic below)."""
    if length <= 0 or v0 >= vmax:
        return min(v0, vmax)
    if math.isinf(accel):
        return vmax
    if math.isinf(jerk):
        return min(math.sqrt(v0 * v0 + 2 * accel * length), vmax)
    knee = accel * accel / jerk  # speed change from which the ramp reaches the acceleration limit
    if length >= (v0 + knee / 2) * 2 * accel / jerk:
        a, b, c = 1 / (2 * accel), v0 / accel + accel / (2 * jerk), v0 * accel / jerk - length
        dv = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    else:  # s^3 + 2 v0 s - length sqrt(jerk) = 0 with s = sqrt(dv): one real root (Cardano)
        p, q = 2 * v0, -length * math.sqrt(jerk)
        root = math.sqrt(q * q / 4 + p ** 3 / 27)
        s = math.copysign(abs(-q / 2 + root) ** (1 / 3), -q / 2 + root) + math.copysign(
            abs(-q / 2 - root) ** (1 / 3), -q / 2 - root)
        dv = s * s
    return min(v0 + dv, vmax)


def rest_to_rest_time(length, vmax: float, accel: float, jerk: float):
    """Time [s] of a straight stop-to-stop move of ``length`` [m]; vectorised over numpy arrays (the
    allocator's travel-time matrices). Closed form of :func:`straight_move` with v_in = v_out = 0."""
    import numpy as np

    d = np.asarray(length, dtype=float)
    if math.isinf(accel):
        out = d / vmax
        return out if out.ndim else float(out)
    if math.isinf(jerk):
        v_full = vmax
        t_full = 2 * vmax / accel + np.maximum(d - vmax * vmax / accel, 0.0) / vmax
        v_tri = np.sqrt(np.maximum(d, 0.0) * accel)
        out = np.where(v_tri >= v_full, t_full, 2 * v_tri / accel)
        return out if out.ndim else float(out)
    knee = accel * accel / jerk  # speed above which a ramp reaches the acceleration limit

    def ramp(v):
        return np.where(v >= knee, v / accel + accel / jerk, 2 * np.sqrt(np.maximum(v, 0.0) / jerk))

    full = float(vmax * ramp(np.float64(vmax)))  # distance of a ramp up to vmax and back down
    with np.errstate(invalid="ignore", over="ignore"):
        cruising = 2 * ramp(np.float64(vmax)) + np.maximum(d - full, 0.0) / vmax
        # peak speed v with v * ramp(v) = d: both branches in closed form
        v_hi = (-(accel / jerk) + np.sqrt((accel / jerk) ** 2 + 4 * np.maximum(d, 0.0) / accel)) * accel / 2
        v_lo = (np.maximum(d, 0.0) * math.sqrt(jerk) / 2) ** (2 / 3)
        peak = np.where(v_lo < knee, v_lo, v_hi)
        out = np.where(d >= full, cruising, 2 * ramp(peak))
    return out if out.ndim else float(out)


# --- legs -----------------------------------------------------------------------------------------


def corner_speed(profile: FlightProfile, turn_rad: float, radius_m: float) -> float:
    """Speed [m/s] at a pass-through waypoint: the turn of ``turn_rad`` (0 = straight on) flown on the arc
    that starts ``radius_m`` before the corner, at the lateral acceleration limit; 0 for a U-turn."""
    if turn_rad < 1e-6:
        return profile.cruise_mps
    if turn_rad > math.pi - 1e-6 or radius_m <= 0:
        return 0.0
    arc_radius = radius_m / math.tan(turn_rad / 2)
    return min(profile.cruise_mps, math.sqrt(profile.accel_mps2 * arc_radius))


def _turn(a: Sequence[float], b: Sequence[float], c: Sequence[float]) -> float:
    ux, uy, vx, vy = b[0] - a[0], b[1] - a[1], c[0] - b[0], c[1] - b[1]
    nu, nv = math.hypot(ux, uy), math.hypot(vx, vy)
    if nu < 1e-9 or nv < 1e-9:
        return math.pi  # a repeated point: no direction to carry speed through
    return math.acos(max(-1.0, min(1.0, (ux * vx + uy * vy) / (nu * nv))))


def leg_moves(profile: FlightProfile, points: Sequence[Sequence[float]]) -> list[Move]:
    """Speed profile of a leg from a stop to a stop through ``points`` [m] (x, y[, z]; only x, y are used):
    corner speeds, then a forward and a backward pass so every segment is flyable."""
    pts = list(points)  # repeated points stay (zero-length moves), so move k always joins points k and k + 1
    lengths = [math.dist(a[:2], b[:2]) for a, b in zip(pts, pts[1:])]
    if not lengths:
        return []
    a, j, vmax = profile.accel_mps2, profile.jerk_mps3, profile.cruise_mps
    speeds = [0.0]
    for k in range(1, len(pts) - 1):
        radius = min(profile.acceptance_m, lengths[k - 1] / 2, lengths[k] / 2)
        speeds.append(corner_speed(profile, _turn(pts[k - 1], pts[k], pts[k + 1]), radius))
    speeds.append(0.0)
    if not math.isinf(vmax):
        for k, length in enumerate(lengths):  # forward: accelerate no faster than allowed
            speeds[k + 1] = min(speeds[k + 1], reachable_speed(length, speeds[k], vmax, a, j))
        for k in range(len(lengths) - 1, -1, -1):  # backward: able to slow down in time
            speeds[k] = min(speeds[k], reachable_speed(lengths[k], speeds[k + 1], vmax, a, j))
    return [straight_move(length, speeds[k], speeds[k + 1], vmax, a, j) for k, length in enumerate(lengths)]


def leg_time(profile: FlightProfile, points: Sequence[Sequence[float]]) -> float:
    """Seconds [s] to fly a leg from a stop to a stop through ``points``."""
    return sum(m.duration for m in leg_moves(profile, points))


def path_length(points: Sequence[Sequence[float]]) -> float:
    return sum(math.dist(a[:2], b[:2]) for a, b in zip(points, points[1:]))


# --- vertical phases and hover --------------------------------------------------------------------


def takeoff_time(profile: FlightProfile) -> float:
    """Arming to the cruise altitude [s]: spool-up, then climb at ``climb_mps``."""
    climb = straight_move(profile.altitude_m, 0.0, 0.0, profile.climb_mps, profile.vertical_accel_mps2,
                          profile.jerk_mps3)
    return profile.takeoff_extra_s + climb.duration


def landing_time(profile: FlightProfile) -> float:
    """Over home at the cruise altitude to disarmed [s]: descend at ``descent_mps`` to
    ``land_slow_alt_m``, then at ``land_mps`` to the ground, then disarm."""
    alt, slow = profile.altitude_m, min(profile.land_slow_alt_m, profile.altitude_m)
    if alt <= 0:
        return 0.0
    land_v = min(profile.land_mps, profile.descent_mps)
    upper = straight_move(alt - slow, 0.0, land_v, max(profile.descent_mps, land_v), profile.vertical_accel_mps2,
                          profile.jerk_mps3) if alt > slow else None
    return (upper.duration if upper else 0.0) + (slow / land_v if slow > 0 else 0.0) + profile.landing_extra_s


def takeoff_energy(profile: FlightProfile) -> float:
    return profile.hover_energy_per_s * takeoff_time(profile) + profile.climb_energy_per_m * profile.altitude_m


def landing_energy(profile: FlightProfile) -> float:
    return profile.hover_energy_per_s * landing_time(profile)


def hover_energy(profile: FlightProfile, seconds: float) -> float:
    return profile.hover_energy_per_s * max(seconds, 0.0)


def leg_energy(profile: FlightProfile, points: Sequence[Sequence[float]]) -> float:
    return profile.energy_per_m * path_length(points)
