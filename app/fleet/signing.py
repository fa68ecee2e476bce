"""MAVLink 2 message signing for one vehicle link: the key, the codec settings, and a relay that signs.

MAVSDK 4.x (the native binding used by the fleet backend) has no message signing: no API, and its
library carries no signing code. So a vehicle whose connection has a ``signing_key`` is reached through
a :class:`SigningRelay` on loopback: MAVSDK talks unsigned MAVLink 2 to the relay, the relay signs every
frame it forwards to the vehicle (HMAC per the MAVLink 2 spec: SHA-256 over key, frame and a 48-bit
timestamp, first 6 bytes, via pymavlink) and forwards to MAVSDK only frames from the vehicle whose
signature checks with the same key; unsigned or wrongly signed frames are dropped and counted.

The key is 32 bytes, configured as 64 hex digits or as a passphrase (hashed with SHA-256, the convention
of MAVProxy's ``signing setup``). It never appears in a repr, a log line or an error message.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import re
import selectors
import socket
import threading
import time
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mav

from app.errors import FleetError, InputError

log = logging.getLogger("agenticswarm.fleet.signing")
#: MAVLink signing timestamps count 10 us units since 2015-01-01T00:00:00Z
EPOCH_2015 = 1_420_070_400
_HEX_KEY = re.compile(r"^[0-9a-fA-F]{64}$")


def signing_key(secret: str) -> bytes:
    """The 32-byte key of a configured secret: 64 hex digits as they are, anything else hashed (SHA-256)."""
    if not secret:
        raise InputError("a MAVLink signing key must not be empty", where="vehicles.signing_key")
    if _HEX_KEY.match(secret):
        return bytes.fromhex(secret)
    return hashlib.sha256(secret.encode("utf-8")).digest()


def signing_timestamp(now: float | None = None) -> int:
    """The MAVLink signing timestamp of ``now`` (unix time [s]): 10 us units since 2015."""
    return int(((time.time() if now is None else now) - EPOCH_2015) * 100_000)


def enable_signing(codec: Any, key: bytes, *, link_id: int = 0, sign_outgoing: bool = True) -> None:
    """Make a pymavlink codec sign what it sends and accept only frames signed with ``key`` (no unsigned
    message is allowed through, not even RADIO_STATUS: nothing in this project needs one)."""
    if len(key) != 32:
        raise InputError("a MAVLink signing key has 32 bytes", where="vehicles.signing_key")
    codec.signing.secret_key = key
    codec.signing.link_id = link_id
    codec.signing.timestamp = signing_timestamp()
    codec.signing.sign_outgoing = sign_outgoing
    codec.signing.allow_unsigned_callback = None  # with a key set: unsigned and badly signed frames are refused


def repack(codec: Any, msg: Any) -> bytes:
    """``msg`` packed again by ``codec`` (signed if it signs), keeping the sender's system, component and
    sequence number, so the vehicle and MAVSDK see the same identities as without the relay."""
    codec.srcSystem, codec.srcComponent, codec.seq = msg.get_srcSystem(), msg.get_srcComponent(), msg.get_seq()
    return msg.pack(codec)


@dataclass
class RelayCounts:
    """What the relay did (tests, diagnostics)."""

    to_vehicle: int = 0
    from_vehicle: int = 0
    rejected: int = 0  # frames from the vehicle side that were unsigned or signed with another key


@dataclass
class _Side:
    sock: socket.socket
    tcp: bool = False
    peer: tuple[str, int] | None = None  # where to send (UDP): fixed for udpout, the last sender otherwise
    fixed: bool = False
    buffer: bytearray = field(default_factory=bytearray)


class SigningRelay:
    """Loopback relay between MAVSDK (unsigned) and one vehicle (signed), on its own thread.

    ``vehicle_url`` is the vehicle's connection as MAVSDK would have used it: ``udpin://ADDR:PORT`` (the
    vehicle sends to that port), ``udpout://HOST:PORT`` (send to the vehicle there) or ``tcpout://HOST:PORT``.
    MAVSDK then connects to :attr:`url` (``udpout://127.0.0.1:P``).
    """

    def __init__(self, vehicle_url: str, key: bytes, *, link_id: int = 0) -> None:
        scheme, _, address = vehicle_url.partition("://")
        host, _, port = address.rpartition(":")
        if scheme not in ("udpin", "udpout", "tcpout") or not port.isdigit():
            raise InputError(f"MAVLink signing works over udpin://, udpout:// and tcpout:// links, not "
                             f"{scheme}://", where="vehicles.url")
        self.counts = RelayCounts()
        self._selector = selectors.DefaultSelector()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        # towards MAVSDK: decode its unsigned frames; towards the vehicle: sign them, check what comes back
        self._from_gcs = mav.MAVLink(None)
        self._from_gcs.robust_parsing = True
        self._signer = mav.MAVLink(None)
        enable_signing(self._signer, key, link_id=link_id)
        self._checker = mav.MAVLink(None)
        self._checker.robust_parsing = True
        enable_signing(self._checker, key, link_id=link_id, sign_outgoing=False)
        self._plain = mav.MAVLink(None)
        gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        gcs.bind(("127.0.0.1", 0))
        self._gcs = _Side(gcs)
        self.url = f"udpout://127.0.0.1:{gcs.getsockname()[1]}"
        try:
            self._vehicle = self._open_vehicle(scheme, host or "127.0.0.1", int(port))
        except OSError as exc:
            gcs.close()
            raise FleetError(f"cannot open the signed link {scheme}://{host}:{port} ({exc.strerror})",
                             where="vehicles.url") from None
        for side in (self._gcs, self._vehicle):
            side.sock.setblocking(False)
            self._selector.register(side.sock, selectors.EVENT_READ, side)
        self._thread = threading.Thread(target=self._run, name="mavlink-signing", daemon=True)

    @staticmethod
    def _open_vehicle(scheme: str, host: str, port: int) -> _Side:
        if scheme == "tcpout":
            sock = socket.create_connection((host, port), timeout=5.0)
            return _Side(sock, tcp=True)
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        if scheme == "udpin":
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.bind((host, port))
            return _Side(sock)
        sock.bind(("0.0.0.0" if host not in ("127.0.0.1", "localhost") else "127.0.0.1", 0))
        return _Side(sock, peer=(host, port), fixed=True)

    def start(self) -> SigningRelay:
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(2.0)
        for side in (self._gcs, self._vehicle):
            with contextlib.suppress(KeyError, ValueError, OSError):
                self._selector.unregister(side.sock)
            side.sock.close()
        self._selector.close()

    def __repr__(self) -> str:  # never the key
        return f"SigningRelay(url={self.url!r})"

    # --- the loop ------------------------------------------------------------------------------

    def _run(self) -> None:
        while not self._stop.is_set():
            for key, _ in self._selector.select(0.05):
                side: _Side = key.data
                try:
                    data = self._receive(side)
                except (BlockingIOError, InterruptedError):
                    continue
                except OSError:
                    log.warning("signed link closed", extra={"relay": self.url})
                    return
                if data:
                    self._forward(side, data)

    def _receive(self, side: _Side) -> bytes:
        if side.tcp:
            data = side.sock.recv(65536)
            if not data:
                raise ConnectionResetError
            return data
        data, peer = side.sock.recvfrom(65536)
        if not side.fixed:
            side.peer = peer
        return data

    def _forward(self, side: _Side, data: bytes) -> None:
        to_vehicle = side is self._gcs
        codec = self._from_gcs if to_vehicle else self._checker
        try:
            messages = codec.parse_buffer(data) or []
        except mav.MAVError:
            messages = []
        for msg in messages:
            if msg.get_type() == "BAD_DATA":
                if not to_vehicle:
                    self.counts.rejected += 1  # unsigned, another key, a replayed timestamp, or noise
                continue
            frame = repack(self._signer if to_vehicle else self._plain, msg)
            target = self._vehicle if to_vehicle else self._gcs
            self._send(target, frame)
            if to_vehicle:
                self.counts.to_vehicle += 1
            else:
                self.counts.from_vehicle += 1

    @staticmethod
    def _send(side: _Side, frame: bytes) -> None:
        with contextlib.suppress(OSError):
            if side.tcp:
                side.sock.sendall(frame)
            elif side.peer is not None:
                side.sock.sendto(frame, side.peer)
