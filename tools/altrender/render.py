"""Turns a laid-out Scene into an RGB float image."""
import math

import cv2
import numpy as np

from . import draw
from .core import fbm
from .textures import Textures


class Renderer:
    def __init__(self, scene):
        self.s = scene
        self.H, self.W, self.mpp = scene.H, scene.W, scene.mpp
        self.rng = np.random.default_rng(scene.rng.integers(1 << 31))
        self.tex = Textures(self.H, self.W, self.mpp, self.rng, scene.look)
        self.img = np.zeros((self.H, self.W, 3), np.float32)
        self.shadow = np.zeros((self.H, self.W), np.uint8)
        sd = scene.sun_dir()
        el = math.radians(scene.sun_elev)
        self.light = np.array([sd[0] * math.cos(el), sd[1] * math.cos(el), math.sin(el)])

    # ------------------------------------------------------------ low-level helpers
    def box(self, poly, pad=2):
        x0 = max(0, int(math.floor(poly[:, 0].min())) - pad)
        y0 = max(0, int(math.floor(poly[:, 1].min())) - pad)
        x1 = min(self.W, int(math.ceil(poly[:, 0].max())) + pad + 1)
        y1 = min(self.H, int(math.ceil(poly[:, 1].max())) + pad + 1)
        if x1 <= x0 or y1 <= y0:
            return None
        return x0, y0, x1, y1

    def mask(self, poly, b, aa=True):
        x0, y0, x1, y1 = b
        m = np.zeros((y1 - y0, x1 - x0), np.uint8)
        pts = np.round((poly - [x0, y0]) * 16).astype(np.int32)
        cv2.fillPoly(m, [pts], 255, cv2.LINE_AA if aa else cv2.LINE_8, shift=4)
        return m.astype(np.float32) / 255.0

    def blend(self, b, alpha, colour):
        x0, y0, x1, y1 = b
        reg = self.img[y0:y1, x0:x1]
        c = np.asarray(colour, np.float32)
        if c.ndim == 1:
            c = c[None, None, :]
        a = alpha[..., None]
        reg[:] = reg * (1 - a) + c * a

    def paint(self, poly, colour, alpha=1.0, b=None):
        """colour: RGB triple, a full-frame texture, or callable(b) -> local RGB."""
        b = b or self.box(poly)
        if b is None:
            return None
        m = self.mask(poly, b) * alpha
        if callable(colour):
            colour = colour(b)
        elif np.ndim(colour) == 3 and np.shape(colour)[0] == self.H:
            x0, y0, x1, y1 = b
            colour = colour[y0:y1, x0:x1]
        self.blend(b, m, colour)
        return b

    def line(self, pts, colour, width_px, alpha=1.0, closed=False):
        pts = np.asarray(pts, np.float64)
        b = self.box(pts, pad=int(width_px) + 3)
        if b is None:
            return
        x0, y0, x1, y1 = b
        m = np.zeros((y1 - y0, x1 - x0), np.uint8)
        t = max(1, int(round(width_px)))
        p = np.round((pts - [x0, y0]) * 16).astype(np.int32)
        cv2.polylines(m, [p], closed, 255, t, cv2.LINE_AA, shift=4)
        a = m.astype(np.float32) / 255 * alpha * min(1.0, width_px / t if width_px < 1 else 1.0)
        self.blend(b, a, colour)

    def uv(self, b, cx, cy, ang):
        """Local metric coordinates (u along `ang`, v across) for a crop."""
        x0, y0, x1, y1 = b
        yy, xx = np.mgrid[y0:y1, x0:x1].astype(np.float32)
        dx, dy = xx - cx, yy - cy
        c, s = math.cos(ang), math.sin(ang)
        return (dx * c + dy * s) * self.mpp, (-dx * s + dy * c) * self.mpp

    def noise(self, b, metres, octaves=3):
        x0, y0, x1, y1 = b
        return fbm(self.rng, y1 - y0, x1 - x0, metres / self.mpp, octaves)

    def shade_height(self, hf):
        """Lambert shading of a height field (metres) sampled on the pixel grid."""
        if min(hf.shape) < 3:
            return np.full(hf.shape, 0.7, np.float32)
        gy, gx = np.gradient(hf, self.mpp)
        n = np.stack([-gx, -gy, np.ones_like(hf)], -1)
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        return np.clip(n @ self.light.astype(np.float32), 0, 1)

    # ------------------------------------------------------------ shadows
    def cast(self, poly, h0, h1):
        """Shadow of a vertical prism spanning heights h0..h1 above the ground."""
        if h1 <= 0:
            return
        d = self.s.shadow_vec()
        a, c = poly + d * h0, poly + d * h1
        pts = [a, c]
        n = len(poly)
        for i in range(n):
            pts.append(np.array([a[i - 1], a[i], c[i], c[i - 1]]))
        for p in pts:
            # one call per piece: fillPoly with several contours uses even-odd filling
            cv2.fillPoly(self.shadow, [np.round(p * 4).astype(np.int32)], 255, cv2.LINE_8, shift=2)

    def apply_shadow(self):
        look = self.s.look
        s = self.shadow.astype(np.float32) / 255
        s = cv2.GaussianBlur(s, (0, 0), max(0.5, 0.12 / self.mpp))
        strength = look.get("shadow", 0.55)
        tint = np.array(look.get("shadow_tint", [0.92, 0.97, 1.12]), np.float32)
        f = 1 - strength * s[..., None] * (2 - tint)[None, None, :] / 1.0
        self.img *= np.clip(f, 0.05, 1)
        self.shadow[:] = 0

    # ------------------------------------------------------------ pipeline
    def render(self):
        items = self.s.items
        for it in items:
            if it.layer == self.s.GROUND:
                draw.dispatch(self, it)
        for it in items:
            if it.layer == self.s.FLAT:
                draw.dispatch(self, it)
        solids = sorted([it for it in items if it.layer == self.s.SOLID], key=lambda i: i.height)
        for it in solids:
            draw.cast_shadow(self, it)
        self.apply_shadow()
        for it in solids:
            draw.dispatch(self, it)
        for layer in (self.s.FIRE, self.s.SMOKE):
            for it in items:
                if it.layer == layer:
                    draw.dispatch(self, it)
        return np.clip(self.img, 0, 1)
