"""Simulated vehicles that speak real MAVLink, for tests, benchmarks and the demo.

Why pure pymavlink rather than MAVSDK's server plugins: one small state machine covers both heartbeat
flavours (MAV_AUTOPILOT_PX4 with PX4 custom modes, MAV_AUTOPILOT_ARDUPILOTMEGA with ArduCopter modes),
which MAVSDK's server side cannot (it always looks like a generic PX4-style autopilot), and every command
is answered explicitly, so nothing times out unanswered. The MAVSDK client under test is the real one.
"""

from app.fleet.sim.autopilot import Flavour, SimAutopilot, VehicleSpec
from app.fleet.sim.fleet import SimFleet

__all__ = ["Flavour", "SimAutopilot", "SimFleet", "VehicleSpec"]
