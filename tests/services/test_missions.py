"""Mission service pieces below HTTP: the live channel (bounded queues, coalesced telemetry, late
joiners) and input decoding (images that are not images, decompression bombs)."""

from __future__ import annotations

import asyncio
import struct
import zlib

import cv2
import numpy as np
import pytest

from app.errors import InputError
from app.execution.broadcast import MissionChannel
from app.services.images import decode_image

pytestmark = pytest.mark.anyio


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


def channel(queue_size: int = 8, hz: float = 5.0) -> MissionChannel:
    return MissionChannel(queue_size=queue_size, telemetry_hz=hz, snapshot=lambda: {"status": "executing"})


async def test_late_subscriber_gets_state_first_and_a_reader_that_stops_is_dropped():
    live = channel(queue_size=8)
    sub = live.subscribe()
    assert sub.queue.get_nowait() == {"type": "state", "status": "executing"}
    for i in range(8):
        live.publish({"type": "task", "i": i})
    assert not sub.dropped and live.subscribers == 1
    live.publish({"type": "task", "i": 8})  # ninth message: the queue is full
    assert sub.dropped and sub.closed.is_set() and live.subscribers == 0
    reader = live.subscribe()  # others are unaffected
    live.publish({"type": "task"})
    assert reader.queue.qsize() == 2


async def test_telemetry_is_coalesced_to_the_bounded_rate():
    """Property: however fast samples arrive, a subscriber gets at most ~hz frames a second, newest sample each."""
    live = channel(queue_size=1000, hz=10.0)
    sub = live.subscribe()
    sub.queue.get_nowait()
    t0 = asyncio.get_running_loop().time()
    n = 0
    while asyncio.get_running_loop().time() - t0 < 0.5:
        live.telemetry("A", {"uav": "A", "n": n})
        n += 1
        await asyncio.sleep(0.001)
    await asyncio.sleep(0.15)
    frames = [sub.queue.get_nowait() for _ in range(sub.queue.qsize())]
    assert n > 100 and 4 <= len(frames) <= 8
    assert frames[-1]["uavs"][0]["n"] == n - 1


async def test_finish_ends_every_stream():
    live = channel()
    sub = live.subscribe()
    live.finish({"type": "completed"})
    messages = [sub.queue.get_nowait() for _ in range(sub.queue.qsize())]
    assert [m["type"] for m in messages] == ["state", "completed", "end"] and live.finished


def png_header(width: int, height: int) -> bytes:
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    chunk = b"IHDR" + ihdr
    return b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + chunk + struct.pack(">I", zlib.crc32(chunk))


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        (b"GIF89a....", "not a PNG or JPEG"),
        (b"\x89PNG\r\n\x1a\n" + b"\0" * 40, "could not be decoded"),
        (png_header(100_000, 100_000), "pixels"),  # a decompression bomb is refused from its header
        (b"\xff\xd8\xff\xe0garbage", "could not be decoded"),
    ],
)
def test_images_that_are_not_images(data, needle):
    with pytest.raises(InputError, match=needle):
        decode_image(data, max_pixels=40_000_000)


def test_a_real_png_decodes_to_rgb():
    bgr = np.zeros((20, 30, 3), np.uint8)
    bgr[:, :, 2] = 255  # red in OpenCV's BGR
    image, name = decode_image(cv2.imencode(".png", bgr)[1].tobytes(), max_pixels=10_000)
    assert name == "image.png" and image.shape == (20, 30, 3) and image[0, 0].tolist() == [255, 0, 0]
