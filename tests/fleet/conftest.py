"""Fleet fixtures: ``released`` fails a test that leaves a thread, socket or descriptor behind."""

from __future__ import annotations

import pytest

from tests.fleet.mavlink_support import assert_released, resources


@pytest.fixture
def released():
    before = resources()
    yield
    assert_released(before)
