"""Pictures in and out of the service: decoding an uploaded image within the pixel limit, and the
overlay PNG of a stored mission (objects, targets, routes)."""

from __future__ import annotations

import cv2
import numpy as np

from app.errors import InputError
from app.storage.repository import MissionRecord


def decode_image(data: bytes | None, *, max_pixels: int) -> tuple[np.ndarray | None, str]:
    """RGB array and the file name to store it under; raises InputError for anything not a PNG/JPEG."""
    if data is None:
        return None, ""
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        name = "image.png"
    elif data[:3] == b"\xff\xd8\xff":
        name = "image.jpg"
    else:
        raise InputError(f"the image is not a PNG or JPEG file ({len(data)} bytes starting {data[:8]!r})",
                         where="image")
    if name == "image.png" and len(data) >= 24:  # IHDR: refuse a decompression bomb before decoding it
        width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
        if width * height > max_pixels:
            raise InputError(f"the image has {width}x{height} pixels, more than {max_pixels} "
                             "(AGENTICSWARM_MAX_IMAGE_PIXELS)", where="image")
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
