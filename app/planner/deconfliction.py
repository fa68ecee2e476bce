"""Optional spatial deconfliction: distinct altitude layers, or a check of horizontal separation
in time that lifts conflicting routes onto their own layer."""

from __future__ import annotations

import math

from app.domain.fleet import Fleet
from app.domain.plan import Route
from app.planner.problem import PlannerConfig

SAMPLE_S = 0.5


def position_at(route: Route, t: float, speed_mps: float) -> tuple[float, float]:
    """Horizontal position [m] at mission time ``t`` [s], flying the waypoints at ``speed_mps`` and
    holding at each task until its scheduled end."""
    wps = [w[:2] for w in route.waypoints]
    clock = route.start_s
    served = {idx: entry for entry, idx in ((e, route.task_waypoints.get(e.task)) for e in route.schedule) if idx is not None}
    for k, (a, b) in enumerate(zip(wps, wps[1:])):
        seg = math.dist(a, b)
        dt = seg / speed_mps
        if t <= clock + dt:
            f = 0.0 if dt == 0 else (t - clock) / dt
            return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))
        clock += dt
        entry = served.get(k + 1)
        if entry is not None:
            clock = max(clock, entry.end_s)
            if t <= clock:
                return b
    return wps[-1]


def deconflict(routes: list[Route], fleet: Fleet, config: PlannerConfig) -> tuple[list[Route], list[str]]:
    """Apply the configured deconfliction; returns new routes and human-readable warnings."""
    layer = {r.uav: 0 for r in routes}
    warnings: list[str] = []
    if config.deconfliction == "altitude_layers":
        for k, r in enumerate(routes):
            layer[r.uav] = k
    elif config.deconfliction == "separation_check":
        speeds = {u.id: u.speed_mps for u in fleet.uavs}
        horizon = max((r.start_s + r.duration_s for r in routes), default=0.0)
        for i, a in enumerate(routes):
            for b in routes[i + 1 :]:
                t = min(a.start_s, b.start_s)
                while t <= horizon:
                    pa, pb = position_at(a, t, speeds[a.uav]), position_at(b, t, speeds[b.uav])
                    if math.dist(pa, pb) < config.min_separation_m and layer[a.uav] == layer[b.uav]:
                        layer[b.uav] = max(layer.values()) + 1
                        warnings.append(f"{a.uav} and {b.uav} come within {math.dist(pa, pb):.1f} m at "
                                        f"t={t:.1f} s; {b.uav} lifted to layer {layer[b.uav]}")
                        break
                    t += SAMPLE_S
    out = []
    for r in routes:
        dz = layer[r.uav] * config.altitude_layer_spacing_m
        out.append(r.model_copy(update={"waypoints": [(x, y, z + dz) for x, y, z in r.waypoints]}))
    return out, warnings
