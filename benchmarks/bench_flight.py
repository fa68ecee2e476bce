"""Flight-model calibration (issue 17): the small_city SmallDrone_1 route flown on ArduCopter 4.6.2 SITL,
planned with the paper's linear model and with the flight model, against what the vehicle flew.

    python benchmarks/bench_flight.py [--json]

The route is the stored one (benchmarks/data/small_city_smalldrone1.json: 15 waypoints, 6 holds of 3 s);
the flown figures are the issue's (route 144.5 s from reaching altitude to back over home, about 18 s of
take-off and 37 s of landing). Constants are ArduCopter's parameter defaults except the three fitted here:
spool-up (take-off extra), disarm delay (landing extra) and the effective corner radius; with three
aggregate figures the fit is exact by construction, so the WPNAV_RADIUS default (2 m) is shown beside it
as the unfitted prediction. The emulator then flies the planned route with the same model.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from app.domain import flight
from app.domain.energy import FlightEnergyModel, LinearEnergyModel
from app.domain.execution import RouteUpload, TaskEvent, TaskEventKind, TaskItem
from app.domain.fleet import UAV, Fleet
from app.fleet.emulator import MissionEmulator

DATA = ROOT / "benchmarks" / "data" / "small_city_smalldrone1.json"
HOLD_S = 3.0


def legs_of(route: dict) -> list[list]:
    """The route cut at its task waypoints (stops)."""
    wps = route["waypoints"]
    cuts = [0, *sorted(route["task_waypoints"].values()), len(wps) - 1]
    return [wps[a : b + 1] for a, b in zip(cuts, cuts[1:])]


def phases(profile: flight.FlightProfile, route: dict) -> dict[str, float]:
    """Planned take-off, route (altitude reached -> over home) and landing [s]."""
    holds = HOLD_S * len(route["task_waypoints"])
    moving = sum(flight.leg_time(profile, leg) for leg in legs_of(route))
    takeoff, landing = flight.takeoff_time(profile), flight.landing_time(profile)
    return {"takeoff_s": takeoff, "route_s": moving + holds, "landing_s": landing, "total_s": takeoff + moving + holds + landing}


def fit_corner_radius(profile: flight.FlightProfile, route: dict, target_s: float) -> float:
    """Corner radius [m] at which the planned route time equals ``target_s`` (time falls as the radius grows)."""
    lo, hi = 1e-3, 20.0
    for _ in range(50):
        mid = (lo * hi) ** 0.5
        lo, hi = (mid, hi) if phases(replace(profile, acceptance_m=mid), route)["route_s"] > target_s else (lo, mid)
    return round((lo * hi) ** 0.5, 2)


def emulated_total(uav: UAV, route: dict) -> float:
    """Arming to landed [s] when the emulator flies the route with the flight model."""
    items = tuple(TaskItem(task=t, waypoint=i, service_s=HOLD_S, energy=0.0) for t, i in route["task_waypoints"].items())
    emu = MissionEmulator(Fleet(uavs=[uav]), step_s=0.5)
    landed: list[float] = []
    emu.subscribe(lambda m: landed.append(m.t) if isinstance(m, TaskEvent) and m.kind == TaskEventKind.landed else None)

    async def fly() -> None:
        await emu.upload(RouteUpload(uav.id, tuple(tuple(w) for w in route["waypoints"]), items))
        await emu.start()
        await emu.advance(1000.0)

    asyncio.run(fly())
    return landed[0]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    data = json.loads(DATA.read_text())
    uav, route, flown = UAV.model_validate(data["uav"]), data["route"], data["flown"]
    flown_total = flown["takeoff_s"] + flown["route_s"] + flown["landing_s"]
    model = FlightEnergyModel()
    reference = model.profile(uav)
    unfitted = replace(reference, acceptance_m=2.0, takeoff_extra_s=0.0, landing_extra_s=0.0)
    linear = phases(LinearEnergyModel().profile(uav), route)
    rows = {"linear model (before)": linear, "ArduCopter defaults, unfitted": phases(unfitted, route),
            "flight model (defaults)": phases(reference, route)}
    fitted = {"corner_radius_m": fit_corner_radius(reference, route, flown["route_s"]),
              "takeoff_extra_s": round(flown["takeoff_s"] - flight.takeoff_time(replace(reference, takeoff_extra_s=0)), 2),
              "landing_extra_s": round(flown["landing_s"] - flight.landing_time(replace(reference, landing_extra_s=0)), 2)}
    emulated = emulated_total(uav, route)
    out = {"uav": uav.id, "waypoints": len(route["waypoints"]), "holds": len(route["task_waypoints"]),
           "distance_m": route["distance_m"], "cruise_mps": uav.speed_mps, "flown": {**flown, "total_s": flown_total},
           "planned": {k: {p: round(v, 1) for p, v in r.items()} for k, r in rows.items()},
           "error_vs_flown_total": {k: round(r["total_s"] / flown_total - 1, 4) for k, r in rows.items()},
           "fitted": fitted, "emulator_total_s": round(emulated, 2),
           "emulator_vs_plan": round(emulated / rows["flight model (defaults)"]["total_s"] - 1, 5)}
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"{uav.id} of small_city: {out['waypoints']} waypoints, {out['holds']} holds of {HOLD_S:g} s, "
          f"{route['distance_m']:.1f} m at {uav.speed_mps:g} m/s")
    print(f"{'':32} {'take-off':>9} {'route':>8} {'landing':>8} {'total':>8} {'vs flown':>9}")
    print(f"{'flown (ArduCopter 4.6.2 SITL)':32} {flown['takeoff_s']:9.1f} {flown['route_s']:8.1f} "
          f"{flown['landing_s']:8.1f} {flown_total:8.1f}")
    for name, r in rows.items():
        print(f"{name:32} {r['takeoff_s']:9.1f} {r['route_s']:8.1f} {r['landing_s']:8.1f} {r['total_s']:8.1f} "
              f"{out['error_vs_flown_total'][name]:+9.1%}")
    print(f"fitted: corner radius {fitted['corner_radius_m']} m, spool-up {fitted['takeoff_extra_s']} s, "
          f"disarm {fitted['landing_extra_s']} s (defaults: {reference.acceptance_m} m, {reference.takeoff_extra_s} s, "
          f"{reference.landing_extra_s} s)")
    print(f"emulator, same model: arming to landed {emulated:.2f} s ({out['emulator_vs_plan']:+.3%} vs plan)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
