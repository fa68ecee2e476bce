"""Georef: the DESIGN.md frame (+x east, +y south at heading 0), rotation by heading, WGS84 to centimetres at
5 km (against geodesics and closed-form points on the equator and the meridian), round trips."""

from __future__ import annotations

import math

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from pyproj import Geod

from app.domain.scenario import GeoReference
from app.fleet.georef import geodetic_to_map, map_to_east_north, map_to_geodetic

WGS84 = Geod(ellps="WGS84")
A, F = 6_378_137.0, 1 / 298.257223563  # WGS84 semi-major axis [m], flattening
CM = 0.01


@pytest.mark.parametrize(
    ("heading", "point", "east_north"),
    [
        (0, (1, 0), (1, 0)),  # +x east
        (0, (0, 1), (0, -1)),  # +y south
        (90, (1, 0), (0, -1)),  # image up points east: +x points south
        (90, (0, 1), (-1, 0)),  # ... and +y west
        (180, (1, 0), (-1, 0)),
    ],
)
def test_axes_follow_the_heading(heading, point, east_north):
    got = map_to_east_north(*point, heading)
    assert got == pytest.approx(east_north, abs=1e-12)


def test_origin_and_altitude():
    ref = GeoReference(lat=47.3977, lon=8.5456, alt_m=488.0, heading_deg=0)
    assert map_to_geodetic((0, 0), ref) == pytest.approx((47.3977, 8.5456, 488.0))
    assert map_to_geodetic((0, 100.0, 5.0), ref)[2] == pytest.approx(493.0)


def test_closed_form_points_at_5_km():
    """On the equator 5 km east is 5000 / a radians of longitude; 5 km north is 5000 / (a (1 - e^2)) radians
    of latitude (meridian radius at the equator; the next term is far below a millimetre)."""
    ref = GeoReference(lat=0.0, lon=0.0, alt_m=0.0, heading_deg=0)
    lat, lon, _ = map_to_geodetic((5000.0, 0.0), ref)
    assert lat == pytest.approx(0.0, abs=1e-12) and math.radians(lon) * A == pytest.approx(5000.0, abs=CM)
    e2 = F * (2 - F)
    lat, lon, _ = map_to_geodetic((0.0, -5000.0), ref)
    assert lon == pytest.approx(0.0, abs=1e-12) and math.radians(lat) * A * (1 - e2) == pytest.approx(5000.0, abs=CM)


@pytest.mark.parametrize("origin", [(40.4168, -3.7038), (47.3977, 8.5456), (-33.8688, 151.2093), (64.1466, -21.9426)])
@pytest.mark.parametrize("bearing", [0, 37, 90, 145, 220, 300])
def test_points_5_km_out_are_on_the_geodesic_to_a_centimetre(origin, bearing):
    """A map point 5 km from the origin along a bearing is where the WGS84 geodesic puts it (pyproj.Geod,
    Karney's algorithm), to under a centimetre; the spherical model this replaced was metres off."""
    lat0, lon0 = origin
    ref = GeoReference(lat=lat0, lon=lon0, alt_m=0.0, heading_deg=0)
    east, north = 5000 * math.sin(math.radians(bearing)), 5000 * math.cos(math.radians(bearing))
    lat, lon, _ = map_to_geodetic((east, -north), ref)
    true_lon, true_lat, _ = WGS84.fwd(lon0, lat0, bearing, 5000.0)
    assert WGS84.inv(lon, lat, true_lon, true_lat)[2] < CM


def test_distances_between_map_points_are_true_at_scene_scale():
    """Two points 200 m apart 2 km from the origin: the geodesic between them is 200 m to a centimetre
    (issue 14 measured 0.56 m off at 200 m)."""
    ref = GeoReference(lat=40.4168, lon=-3.7038, alt_m=650.0, heading_deg=30)
    a, b = map_to_geodetic((2000.0, 1000.0), ref), map_to_geodetic((2160.0, 1120.0), ref)
    assert WGS84.inv(a[1], a[0], b[1], b[0])[2] == pytest.approx(200.0, abs=CM)


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-5000, 5000), y=st.floats(-5000, 5000), heading=st.floats(-360, 360),
       lat=st.floats(-80, 80), lon=st.floats(-179, 179))
@example(x=0.0, y=0.0004, heading=0.0, lat=0.0, lon=0.0)  # PROJ's aeqd snaps it to the centre (0.4 mm lost)
def test_round_trip(x, y, heading, lat, lon):
    """Property: geodetic_to_map inverts map_to_geodetic to well under a millimetre."""
    ref = GeoReference(lat=lat, lon=lon, alt_m=100.0, heading_deg=heading)
    back = geodetic_to_map(*map_to_geodetic((x, y, 3.0), ref)[:2], ref, alt_m=103.0)
    assert back == pytest.approx((x, y, 3.0), abs=1e-4)


@pytest.mark.parametrize("offset", [0.0, 0.0004, 0.003, 0.0099, 0.0101, 0.05])
def test_points_at_the_origin_keep_their_millimetres(offset):
    """Within a centimetre of the origin the plane is its first-order expansion (PROJ's aeqd returns the centre
    itself for points closer than ~0.64 mm); on either side of the switch the round trip and the distance hold."""
    ref = GeoReference(lat=0.0, lon=0.0, alt_m=100.0, heading_deg=0.0)
    lat, lon, _ = map_to_geodetic((offset, offset, 0.0), ref)
    assert geodetic_to_map(lat, lon, ref)[:2] == pytest.approx((offset, offset), abs=1e-6)
    assert WGS84.inv(0.0, 0.0, lon, lat)[2] == pytest.approx(math.hypot(offset, offset), abs=1e-6)
