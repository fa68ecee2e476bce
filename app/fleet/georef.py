"""Map frame <-> WGS84 through a scene's geo-reference (pure functions; exports and MAVSDK use them).

Map frame (DESIGN.md): metres from the image's top-left corner, +x along columns, +y down the
rows. ``heading_deg`` is the bearing of the image's "up" direction, clockwise from true north, so
heading 0 means +x east and +y south. East/north are coordinates of the azimuthal equidistant
projection of the WGS84 ellipsoid centred on the image origin (PROJ ``aeqd`` through pyproj): the
tangent plane at the origin with distances and bearings from it exact, so a point 5 km out is placed
to well under a centimetre (tests/fleet/test_georef.py checks it against geodesics). Altitudes pass
through: AMSL = the origin's ``alt_m`` + height above the map.
"""

from __future__ import annotations

import math
from functools import lru_cache

from pyproj import Geod, Transformer

from app.domain.scenario import GeoReference


@lru_cache(maxsize=64)
def _tangent_plane(lat: float, lon: float) -> Transformer:
    """(lon, lat) [deg] -> (east, north) [m] on the plane tangent at (lat, lon)."""
    local = f"+proj=aeqd +lat_0={lat!r} +lon_0={lon!r} +x_0=0 +y_0=0 +ellps=WGS84 +units=m +no_defs"
    return Transformer.from_crs("EPSG:4326", local, always_xy=True)


def map_to_east_north(x: float, y: float, heading_deg: float) -> tuple[float, float]:
    """(east, north) [m] of a map point (x, y) [m] for an image whose up points to ``heading_deg``."""
    h = math.radians(heading_deg)
    return x * math.cos(h) - y * math.sin(h), -x * math.sin(h) - y * math.cos(h)


def east_north_to_map(east: float, north: float, heading_deg: float) -> tuple[float, float]:
    """Inverse of :func:`map_to_east_north`."""
    h = math.radians(heading_deg)
    return east * math.cos(h) - north * math.sin(h), -east * math.sin(h) - north * math.cos(h)


#: WGS84 semi-major axis [m] and first eccentricity squared, as PROJ has them
_WGS84 = Geod(ellps="WGS84")
_A, _E2 = _WGS84.a, _WGS84.es
#: within this distance of the origin [m] the plane is its first-order expansion: PROJ's aeqd snaps a point
#: closer than 1e-10 rad (about 0.64 mm) to the centre itself, and the expansion's error here is ~1e-11 m
_NEAR_ORIGIN_M = 0.01


def _radii(lat: float) -> tuple[float, float]:
    """Meridian and prime-vertical radii of curvature [m] at ``lat`` [deg]."""
    w = 1.0 - _E2 * math.sin(math.radians(lat)) ** 2
    return _A * (1.0 - _E2) / w ** 1.5, _A / math.sqrt(w)


def map_to_geodetic(point: tuple[float, ...], ref: GeoReference) -> tuple[float, float, float]:
    """(lat [deg], lon [deg], alt AMSL [m]) of a map point (x, y[, z]) [m]; z is height above the map."""
    east, north = map_to_east_north(point[0], point[1], ref.heading_deg)
    if math.hypot(east, north) < _NEAR_ORIGIN_M:
        meridian, prime = _radii(ref.lat)
        lat = ref.lat + math.degrees(north / meridian)
        lon = ref.lon + math.degrees(east / (prime * math.cos(math.radians(ref.lat))))
    else:
        lon, lat = _tangent_plane(ref.lat, ref.lon).transform(east, north, direction="INVERSE")
    z = point[2] if len(point) > 2 else 0.0
    return lat, lon, ref.alt_m + z


def geodetic_to_map(lat: float, lon: float, ref: GeoReference, alt_m: float | None = None) -> tuple[float, float, float]:
    """Map point (x, y, z) [m] of a WGS84 position; z is height above the map (0 without ``alt_m``)."""
    east, north = _tangent_plane(ref.lat, ref.lon).transform(lon, lat)
    if math.hypot(east, north) < _NEAR_ORIGIN_M:  # the same expansion as map_to_geodetic's near the origin
        meridian, prime = _radii(ref.lat)
        north = math.radians(lat - ref.lat) * meridian
        east = math.radians((lon - ref.lon + 180.0) % 360.0 - 180.0) * prime * math.cos(math.radians(ref.lat))
    x, y = east_north_to_map(east, north, ref.heading_deg)
    return x, y, (alt_m - ref.alt_m) if alt_m is not None else 0.0
