"""Pictures in and out of the service: decoding an uploaded image within the pixel limit, and the
overlay PNG of a stored mission (objects, targets, routes)."""

from __future__ import annotations

import cv2
import numpy as np

from app.errors import InputError
from app.storage.repository import MissionRecord

_JPEG_SOF = frozenset({0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF})
_JPEG_NO_LENGTH = frozenset({0x01, *range(0xD0, 0xD9)})  # TEM, RST0-7, SOI


def _jpeg_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from a JPEG's frame header (SOF), walking the marker segments; None without one."""
    i = 2
    while i + 4 <= len(data):
        if data[i] != 0xFF:
            return None
        marker = data[i + 1]
        if marker == 0xFF:  # fill byte
            i += 1
            continue
        if marker in _JPEG_NO_LENGTH:
            i += 2
            continue
        if marker in (0xD9, 0xDA):  # end of image, or scan data before any frame header
            return None
        length = int.from_bytes(data[i + 2:i + 4], "big")
        if marker in _JPEG_SOF:
            if i + 9 > len(data) or length < 8:
                return None
            height, width = int.from_bytes(data[i + 5:i + 7], "big"), int.from_bytes(data[i + 7:i + 9], "big")
            return width, height
        if length < 2:
            return None
        i += 2 + length
    return None


def check_image_header(data: bytes, *, max_pixels: int) -> str:
    """The file name to store the image under, after reading its size from the header (PNG IHDR, JPEG SOF)
    *before* anything is decoded, so a small file declaring a huge image (a decompression bomb) is refused."""
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        name, size = "image.png", None
        if len(data) >= 24 and data[12:16] == b"IHDR":
            size = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    elif data[:3] == b"\xff\xd8\xff":
        name, size = "image.jpg", _jpeg_size(data)
    else:
        raise InputError(f"the image is not a PNG or JPEG file ({len(data)} bytes starting {data[:8]!r})",
                         where="image")
    if size is None:
        raise InputError("the image could not be decoded: no size in its header (truncated or corrupt?)",
                         where="image")
    width, height = size
    if width < 8 or height < 8:
        raise InputError(f"the image is {width}x{height} pixels; it must be at least 8x8", where="image")
    if width * height > max_pixels:
        raise InputError(f"the image has {width}x{height} pixels, more than {max_pixels} "
                         "(AGENTICSWARM_MAX_IMAGE_PIXELS)", where="image")
    return name


def decode_image(data: bytes | None, *, max_pixels: int) -> tuple[np.ndarray | None, str]:
    """RGB array and the file name to store it under; raises InputError for anything not a PNG/JPEG
    within the pixel limit (checked on the header before decoding)."""
    if data is None:
        return None, ""
    name = check_image_header(data, max_pixels=max_pixels)
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if image is None or min(image.shape[:2]) < 8:
        raise InputError("the image could not be decoded (truncated or corrupt?), or is smaller than 8x8 pixels",
                         where="image")
    if image.shape[0] * image.shape[1] > max_pixels:
        raise InputError(f"the image has more than {max_pixels} pixels (AGENTICSWARM_MAX_IMAGE_PIXELS)", where="image")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB), name


ROUTE_COLOURS = [(230, 25, 75), (60, 180, 75), (0, 130, 200), (245, 130, 48), (145, 30, 180), (70, 240, 240),
                 (240, 50, 230), (210, 245, 60)]


def overlay_png(record: MissionRecord, background: bytes | None) -> bytes:
    """The scene (or a grey canvas) with object boxes, targets and each UAV's current route."""
    rows, cols = record.inputs["shape"]
    mpp = record.inputs["meters_per_pixel"]
    canvas = None
    if background is not None:
        canvas = cv2.imdecode(np.frombuffer(background, np.uint8), cv2.IMREAD_COLOR)
    if canvas is None:
        canvas = np.full((rows, cols, 3), 235, np.uint8)
    scale = max(1, int(round(max(rows, cols) / 800)))
    for obj in record.planned["semantic_map"]["objects"]:
        x0, y0, x1, y1 = (int(round(v)) for v in obj["bbox"])
        cv2.rectangle(canvas, (x0, y0), (x1, y1), (90, 90, 90), scale)
    to_px = lambda p: (int(round(p[0] / mpp)), int(round(p[1] / mpp)))
    for i, route in enumerate(record.planned["plan"]["routes"]):
        r, g, b = ROUTE_COLOURS[i % len(ROUTE_COLOURS)]
        points = np.array([to_px(w) for w in route["waypoints"]], np.int32)
        if len(points) > 1:
            cv2.polylines(canvas, [points], False, (b, g, r), 2 * scale, cv2.LINE_AA)
        if len(points):
            cv2.circle(canvas, tuple(int(v) for v in points[0]), 4 * scale, (b, g, r), -1)
    for task in record.planned["tasks"]:
        cv2.drawMarker(canvas, to_px(task["target"]["position"]), (0, 0, 255), cv2.MARKER_CROSS, 8 * scale, scale)
    _, png = cv2.imencode(".png", canvas)
    return png.tobytes()


def overlay_job(context: object, deadline: object, record: MissionRecord, background: bytes | None) -> bytes:
    """:func:`overlay_png` as a rendering-pool job (module-level: a worker process receives it by reference)."""
    return overlay_png(record, background)
