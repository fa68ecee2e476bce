"""MAVLink 2 message signing (app.fleet.signing): a signed simulated vehicle obeys only frames signed with
its key, and the MAVSDK backend reaches it through the signing relay."""

from __future__ import annotations

import socket
import threading
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from app.config import Settings, VehicleConnection
from app.domain.scenario import GeoReference
from app.errors import FleetError, InputError
from app.fleet.mavsdk_config import mavsdk_config
from app.fleet.signing import SigningRelay, enable_signing, signing_key
from tests.fleet.mavlink_support import GEOREF, backend_for, run, sim_for, yard_fleet

KEY = bytes(range(32))
OTHER = bytes(range(1, 33))


class Client:
    """A bare ground station on one UDP socket: pymavlink codec, optionally signing."""

    def __init__(self, url: str, key: bytes | None) -> None:
        host, port = url.removeprefix("udpout://").split(":")
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.settimeout(0.1)
        self.target = (host, int(port))
        self.codec = mav.MAVLink(None, srcSystem=255, srcComponent=mav.MAV_COMP_ID_MISSIONPLANNER)
        self.codec.robust_parsing = True
        if key is not None:
            enable_signing(self.codec, key)

    def send(self, msg) -> None:
        self.sock.sendto(msg.pack(self.codec), self.target)

    def acks(self, command: int, within_s: float = 1.5) -> list[int]:
        """Results of COMMAND_ACKs for ``command`` heard within ``within_s``."""
        results, ends = [], time.monotonic() + within_s
        while time.monotonic() < ends:
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                continue
            for msg in self.codec.parse_buffer(data) or []:
                if msg.get_type() == "COMMAND_ACK" and msg.command == command:
                    results.append(msg.result)
            if results:
                break
        return results

    def close(self) -> None:
        self.sock.close()


def arm(system_id: int = 1):
    return mav.MAVLink_command_long_message(system_id, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                            1, 0, 0, 0, 0, 0, 0)


@pytest.mark.parametrize("key, obeyed", [(None, False), (OTHER, False), (KEY, True)],
                         ids=["unsigned", "wrong key", "right key"])
def test_a_signed_vehicle_obeys_only_frames_signed_with_its_key(key, obeyed):
    """Unsigned and wrongly signed ARM commands are dropped (no ACK, not armed, counted as rejected); the
    same command signed with the vehicle's key is acknowledged and arms it."""
    fleet = yard_fleet(1)
    with sim_for(fleet, ("px4",), signing_key=KEY) as sim:
        client = Client(sim.urls()["U0"], key)
        try:
            time.sleep(0.4)  # booted (sensors healthy after 0.3 mission s)
            client.send(arm())
            acks = client.acks(mav.MAV_CMD_COMPONENT_ARM_DISARM)
            state = sim.state("U0")
            rejected = sim.vehicles["U0"].rejected
        finally:
            client.close()
    if obeyed:
        assert acks == [mav.MAV_RESULT_ACCEPTED] and state["armed"] is True and rejected == 0
    else:
        assert acks == [] and state["armed"] is False and rejected >= 1


def test_mavsdk_flies_a_signed_vehicle_through_the_relay_and_cannot_without_the_key():
    """With the key the backend (MAVSDK, which cannot sign) passes every readiness gate (connected, health,
    position, home: two-way traffic) through
    the relay, which signs its frames (and whose thread ends with the backend); a relay holding another key hears nothing from the vehicle (every
    frame rejected) and the 'connected' gate fails."""
    fleet = yard_fleet(1)

    async def fly(key: bytes):
        with sim_for(fleet, ("px4",), signing_key=KEY) as sim:
            backend = backend_for(fleet, sim, connect_timeout_s=3.0)
            link = backend.config.vehicles["U0"]
            backend.config.vehicles["U0"] = type(link)(link.url, link.system_id, link.flavour, key)
            backend._crafts["U0"].link = backend.config.vehicles["U0"]
            try:
                await backend.connect()
                relay = backend._relays[0]
                armed = sim.state("U0")["armed"]
                return "connected", relay.counts, armed, sim.vehicles["U0"].rejected
            except FleetError as exc:
                return str(exc), backend._relays[0].counts, None, sim.vehicles["U0"].rejected
            finally:
                relays = list(backend._relays)
                await backend.close()
                assert len(relays) == 1 and not [t for t in threading.enumerate() if t.name == "mavlink-signing"]
                assert relays[0]._gcs.sock.fileno() == -1 and relays[0]._vehicle.sock.fileno() == -1

    outcome, counts, _, vehicle_rejected = run(fly(KEY), 30.0)
    assert outcome == "connected"
    assert counts.to_vehicle > 0 and counts.from_vehicle > 0 and counts.rejected == 0 and vehicle_rejected == 0
    outcome, counts, _, vehicle_rejected = run(fly(OTHER), 30.0)
    assert outcome != "connected" and "U0" in outcome
    assert counts.from_vehicle == 0 and counts.rejected > 0 and vehicle_rejected > 0


def test_the_key_is_parsed_from_settings_and_never_shown():
    """64 hex digits are the key; a passphrase is hashed (SHA-256); the configured secret never appears in
    the settings' dump, the link's repr or the relay's repr."""
    hex_key = KEY.hex()
    assert signing_key(hex_key) == KEY
    assert len(signing_key("correct horse battery staple")) == 32
    with pytest.raises(InputError):
        signing_key("")
    settings = Settings(mavsdk_vehicles={"U0": VehicleConnection(url="udpout://127.0.0.1:14540", system_id=1,
                                                                   signing_key=hex_key)})
    assert hex_key not in settings.model_dump_json() and hex_key not in repr(settings)
    config = mavsdk_config(settings, fleet=yard_fleet(1), georef=GeoReference(**GEOREF.model_dump()))
    assert config.vehicles["U0"].signing_key == KEY and hex_key not in repr(config)
    relay = SigningRelay("udpout://127.0.0.1:14540", KEY)
    try:
        assert KEY.hex() not in repr(relay) and relay.url.startswith("udpout://127.0.0.1:")
    finally:
        relay.close()


def test_links_the_relay_cannot_sign_are_refused_up_front():
    with pytest.raises(InputError):
        SigningRelay("serial:///dev/ttyUSB0:57600", KEY)

