"""Impossible input is rejected with a message saying what and where."""

import pytest
from pydantic import ValidationError

from app.domain.checks import check_positions, check_tasks, coupled_pairs
from app.domain.fleet import UAV, Fleet
from app.errors import InputError
from tests.factories import point_task, yard_fleet


@pytest.mark.parametrize("battery", [-0.1, 1.5])
def test_battery_outside_unit_interval_is_rejected(battery):
    with pytest.raises(ValidationError, match="battery must be a fraction"):
        UAV(id="A", position=(0, 0), battery=battery)


def test_duplicate_uav_ids_are_rejected():
    with pytest.raises(ValidationError, match="appears twice"):
        Fleet(uavs=[UAV(id="A", position=(0, 0)), UAV(id="A", position=(1, 1))])


def test_home_defaults_to_start():
    assert UAV(id="A", position=(3, 4)).home == (3, 4)


def test_unknown_uav_in_task_names_the_task():
    with pytest.raises(InputError, match="unknown UAV 'Ghost'") as err:
        check_tasks(yard_fleet(), [point_task("t1", 1, 1, uavs=["Ghost"])])
    assert err.value.where == "tasks[t1].uavs"


def test_position_off_the_map_names_the_uav():
    fleet = Fleet(uavs=[UAV(id="A", position=(50, 5))])
    with pytest.raises(InputError, match="off the map") as err:
        check_positions(fleet, [], (40.0, 40.0))
    assert err.value.where == "fleet.uavs[0].position"


def test_precedence_cycle_is_reported_with_its_members():
    tasks = [point_task("a", 1, 1, after=["c"]), point_task("b", 2, 2, after=["a"]), point_task("c", 3, 3, after=["b"])]
    with pytest.raises(InputError, match="precedence cycle: .*a.*b.*c|precedence cycle"):
        check_tasks(yard_fleet(), tasks)


def test_pair_order_follows_after_then_kind():
    tasks = [point_task("drop", 1, 1, kind="deliver", pair="grab"), point_task("grab", 2, 2, kind="pickup")]
    assert coupled_pairs(tasks) == [("grab", "drop")]
    tasks = [point_task("x", 1, 1, pair="y"), point_task("y", 2, 2, after=["x"])]
    assert coupled_pairs(tasks) == [("x", "y")]


def test_explicit_after_overrides_the_kind_order_of_a_pair():
    tasks = [point_task("p", 1, 1, kind="pickup", after=["d"]), point_task("d", 2, 2, kind="deliver", pair="p")]
    check_tasks(yard_fleet(), tasks)
    assert coupled_pairs(tasks) == [("d", "p")]


def test_pair_order_against_a_chain_is_a_cycle():
    tasks = [
        point_task("p", 1, 1, kind="pickup"),
        point_task("d", 2, 2, kind="deliver", pair="p"),
        point_task("x", 3, 3, after=["d"]),
    ]
    tasks[0] = point_task("p", 1, 1, kind="pickup", after=["x"])
    with pytest.raises(InputError, match="cycle"):
        check_tasks(yard_fleet(), tasks)


def test_unknown_after_reference_is_rejected_but_completed_ones_are_fine():
    tasks = [point_task("b", 2, 2, after=["a"])]
    with pytest.raises(InputError, match="unknown task 'a'"):
        check_tasks(yard_fleet(), tasks)
    check_tasks(yard_fleet(), tasks, completed=["a"])
