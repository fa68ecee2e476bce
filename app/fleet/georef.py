"""Map frame <-> WGS84 through a scene's geo-reference (pure functions; exports and MAVSDK use them).

Map frame (DESIGN.md): metres from the image's top-left corner, +x along columns, +y down the
rows. ``heading_deg`` is the bearing of the image's "up" direction, clockwise from true north, so
heading 0 means +x east and +y south. Positions are projected on the local tangent plane at the
origin (equirectangular), which is accurate to centimetres over the few kilometres a scene spans.
"""

from __future__ import annotations

import math

from app.domain.scenario import GeoReference

EARTH_RADIUS_M = 6_378_137.0  # WGS84 equatorial radius [m]


def map_to_east_north(x: float, y: float, heading_deg: float) -> tuple[float, float]:
    """(east, north) [m] of a map point (x, y) [m] for an image whose up points to ``heading_deg``."""
    h = math.radians(heading_deg)
    return x * math.cos(h) - y * math.sin(h), -x * math.sin(h) - y * math.cos(h)


def east_north_to_map(east: float, north: float, heading_deg: float) -> tuple[float, float]:
    """Inverse of :func:`map_to_east_north`."""
    h = math.radians(heading_deg)
    return east * math.cos(h) - north * math.sin(h), -east * math.sin(h) - north * math.cos(h)


def map_to_geodetic(point: tuple[float, ...], ref: GeoReference) -> tuple[float, float, float]:
    """(lat [deg], lon [deg], alt AMSL [m]) of a map point (x, y[, z]) [m]; z is height above the map."""
    east, north = map_to_east_north(point[0], point[1], ref.heading_deg)
    lat0 = math.radians(ref.lat)
    lat = ref.lat + math.degrees(north / EARTH_RADIUS_M)
    lon = ref.lon + math.degrees(east / (EARTH_RADIUS_M * math.cos(lat0)))
    z = point[2] if len(point) > 2 else 0.0
    return lat, lon, ref.alt_m + z


def geodetic_to_map(lat: float, lon: float, ref: GeoReference, alt_m: float | None = None) -> tuple[float, float, float]:
    """Map point (x, y, z) [m] of a WGS84 position; z is height above the map (0 without ``alt_m``)."""
    lat0 = math.radians(ref.lat)
    north = math.radians(lat - ref.lat) * EARTH_RADIUS_M
    east = math.radians(lon - ref.lon) * EARTH_RADIUS_M * math.cos(lat0)
    x, y = east_north_to_map(east, north, ref.heading_deg)
    return x, y, (alt_m - ref.alt_m) if alt_m is not None else 0.0
