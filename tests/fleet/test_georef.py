"""Georef maths: the DESIGN.md frame (+x east, +y south at heading 0), rotation by heading, round trips."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.domain.scenario import GeoReference
from app.fleet.georef import EARTH_RADIUS_M, geodetic_to_map, map_to_east_north, map_to_geodetic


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


def test_origin_and_scale():
    ref = GeoReference(lat=47.3977, lon=8.5456, alt_m=488.0, heading_deg=0)
    assert map_to_geodetic((0, 0), ref) == pytest.approx((47.3977, 8.5456, 488.0))
    lat, lon, alt = map_to_geodetic((0, 100.0, 5.0), ref)  # 100 m south, 5 m up
    assert (ref.lat - lat) * math.pi / 180 * EARTH_RADIUS_M == pytest.approx(100.0)
    assert lon == pytest.approx(ref.lon) and alt == pytest.approx(493.0)


@given(x=st.floats(-5000, 5000), y=st.floats(-5000, 5000), heading=st.floats(-360, 360),
       lat=st.floats(-80, 80), lon=st.floats(-179, 179))
def test_round_trip(x, y, heading, lat, lon):
    """Property: geodetic_to_map inverts map_to_geodetic to well under a millimetre."""
    ref = GeoReference(lat=lat, lon=lon, alt_m=100.0, heading_deg=heading)
    back = geodetic_to_map(*map_to_geodetic((x, y, 3.0), ref)[:2], ref, alt_m=103.0)
    assert back == pytest.approx((x, y, 3.0), abs=1e-4)
