"""Procedural full-frame ground textures (float32 RGB in [0,1]), sized in metres."""
import math

import cv2
import numpy as np

from .core import fbm


class Textures:
    def __init__(self, H, W, mpp, rng, look):
        self.H, self.W, self.mpp, self.rng, self.look = H, W, mpp, rng, look
        self.cache = {}
        yy, xx = np.mgrid[0:H, 0:W].astype(np.float32)
        self.X, self.Y = xx * mpp, yy * mpp          # metres

    def n(self, metres, octaves=4, pers=0.5):
        return fbm(self.rng, self.H, self.W, metres / self.mpp, octaves, pers)

    def grain(self, amount):
        return (self.rng.standard_normal((self.H, self.W)).astype(np.float32)) * amount

    def fine(self):
        """Clump-scale detail that only matters at high resolution."""
        if self.mpp > 0.12:
            return 0.0
        return 0.07 * self.n(max(0.12, 1.6 * self.mpp), 2)

    def get(self, kind, **kw):
        key = (kind,) + tuple(sorted(kw.items()))
        if key not in self.cache:
            self.cache[key] = np.clip(getattr(self, "t_" + kind)(**kw), 0, 1).astype(np.float32)
        return self.cache[key]

    @staticmethod
    def col(base, shade):
        return np.asarray(base, np.float32)[None, None, :] * shade[..., None]

    # ------------------------------------------------------------------ surfaces
    def t_asphalt(self, tone=0.0):
        base = np.array([0.30, 0.31, 0.33]) + tone
        sh = 1 + 0.06 * self.n(3.0) + 0.05 * self.n(0.4, 2) + self.grain(0.035)
        patch = (self.n(6.0, 3) > 1.1).astype(np.float32)
        patch = cv2.GaussianBlur(patch, (0, 0), 0.7)
        sh *= 1 - 0.12 * patch
        img = self.col(base, sh)
        stain = np.clip(self.n(2.5, 3) - 1.6, 0, 1)
        return img * (1 - 0.35 * stain[..., None])

    def t_concrete(self, slab=5.0, tone=0.0):
        base = np.array([0.62, 0.61, 0.58]) + tone
        sh = 1 + 0.04 * self.n(4.0) + 0.03 * self.n(0.5, 2) + self.grain(0.02)
        # per-slab tone and joints
        ix, iy = np.floor(self.X / slab).astype(np.int64), np.floor(self.Y / slab).astype(np.int64)
        h = ((ix * 73856093) ^ (iy * 19349663)) & 1023
        sh *= 1 + (h.astype(np.float32) / 1023 - 0.5) * 0.07
        jw = max(0.06, 0.6 * self.mpp)
        joint = ((self.X % slab) < jw) | ((self.Y % slab) < jw)
        sh = np.where(joint, sh * 0.84, sh)
        stain = np.clip(self.n(3.0, 3) - 1.3, 0, 1)
        return self.col(base, sh) * (1 - 0.18 * stain[..., None])

    def t_gravel(self, tone=0.0):
        base = np.array([0.58, 0.55, 0.50]) + tone
        sh = 1 + 0.05 * self.n(5.0) + self.grain(0.09) + 0.05 * self.n(0.3, 1)
        img = self.col(base, sh)
        tint = self.n(8.0, 2)[..., None] * np.array([0.02, 0.01, -0.01], np.float32)
        return img + tint

    def t_sand(self):
        base = np.array([0.80, 0.72, 0.56])
        rip = np.sin((self.X * 0.8 + self.Y * 0.35) * 2 * math.pi / 1.3 + 2.5 * self.n(4.0, 2))
        sh = 1 + 0.05 * self.n(6.0) + 0.025 * rip + self.grain(0.03)
        return self.col(base, sh)

    def t_soil(self, furrow=0.0, angle=0.0, tone=0.0):
        base = np.array([0.45, 0.35, 0.25]) + tone
        sh = 1 + 0.06 * self.n(9.0) + 0.05 * self.n(0.6, 2) + self.grain(0.05)
        if furrow:
            u = self.X * math.cos(angle) + self.Y * math.sin(angle)
            sh *= 1 + 0.10 * np.sin(u * 2 * math.pi / max(furrow, 3.2 * self.mpp))
        return self.col(base, sh)

    def t_lawn(self, stripe=2.5, angle=0.0, hue=0.0):
        base = np.array([0.30 + hue, 0.50, 0.20])
        u = self.X * math.cos(angle) + self.Y * math.sin(angle)
        stripes = np.where((np.floor(u / stripe) % 2) == 0, 1.045, 0.955).astype(np.float32)
        stripes = cv2.GaussianBlur(stripes, (0, 0), max(0.5, 0.15 / self.mpp))
        sh = stripes * (1 + 0.06 * self.n(6.0) + 0.04 * self.n(0.5, 2) + self.grain(0.03) + self.fine())
        img = self.col(base, sh)
        dry = 0.6 * np.clip(self.n(14.0, 3) - 1.6, 0, 1)[..., None]
        return img * (1 - dry) + dry * np.array([0.50, 0.50, 0.28], np.float32) * sh[..., None]

    def t_grass(self, hue=0.0):
        base = np.array([0.33 + hue, 0.46, 0.22])
        sh = 1 + 0.10 * self.n(7.0) + 0.07 * self.n(1.0, 2) + self.grain(0.05) + 1.5 * self.fine()
        img = self.col(base, sh)
        dry = np.clip(0.5 * self.n(14.0, 3), 0, 1)[..., None]
        return img * (1 - 0.6 * dry) + 0.6 * dry * np.array([0.52, 0.49, 0.30], np.float32) * sh[..., None]

    def t_crop(self, row=0.8, angle=0.0, green=0.5, tram=18.0):
        u = self.X * math.cos(angle) + self.Y * math.sin(angle)
        period = max(row, 3.2 * self.mpp)
        rows = 0.5 + 0.5 * np.sin(u * 2 * math.pi / period)
        soil = self.t_soil(tone=-0.02)
        vigour = 1 + 0.06 * self.n(15.0, 2)
        plant = self.col([0.26, 0.44 + 0.12 * green, 0.15], vigour + 0.05 * self.n(2.0, 2) + self.grain(0.03))
        cover = 0.45 + 0.5 * green
        a = np.clip(rows * 0.6 + cover - 0.3 + 0.05 * self.n(20.0, 2), 0, 1)[..., None]
        img = soil * (1 - a) + plant * a
        # tractor tramlines: pairs of bare tracks
        tw = max(0.35, 1.1 * self.mpp)
        m = u % tram
        tracks = (np.abs(m - 1.0) < tw) | (np.abs(m - 2.8) < tw)
        tracks = cv2.GaussianBlur(tracks.astype(np.float32), (0, 0), 0.6)[..., None]
        return img * (1 - 0.7 * tracks) + 0.7 * tracks * soil * 1.05

    def t_floor(self, tile=0.6):
        base = np.array([0.72, 0.69, 0.63])
        ix, iy = np.floor(self.X / tile).astype(np.int64), np.floor(self.Y / tile).astype(np.int64)
        h = ((ix * 73856093) ^ (iy * 19349663)) & 255
        sh = 1 + (h.astype(np.float32) / 255 - 0.5) * 0.05 + self.grain(0.02)
        jw = max(0.02, 0.5 * self.mpp)
        sh = np.where(((self.X % tile) < jw) | ((self.Y % tile) < jw), sh * 0.9, sh)
        dust = np.clip(0.5 + 0.4 * self.n(3.0), 0, 1)[..., None]
        img = self.col(base, sh)
        return img * (1 - 0.45 * dust) + 0.45 * dust * np.array([0.55, 0.52, 0.47], np.float32)

    def t_wood(self, angle=0.0):
        base = np.array([0.52, 0.40, 0.27])
        u = self.X * math.cos(angle) + self.Y * math.sin(angle)
        v = -self.X * math.sin(angle) + self.Y * math.cos(angle)
        plank = np.floor(u / 0.25).astype(np.int64)
        h = ((plank * 2654435761) & 255).astype(np.float32) / 255
        sh = 1 + (h - 0.5) * 0.18 + 0.05 * np.sin(v * 7 + h * 20) + self.grain(0.03)
        gap = (u % 0.25) < max(0.02, 0.4 * self.mpp)
        sh = np.where(gap, sh * 0.6, sh)
        return self.col(base, sh * (1 + 0.08 * self.n(4.0)))

    def t_water(self, wind=0.0, deep=(0.10, 0.22, 0.27), glint_x=0.6, glint_y=0.4):
        deepc = np.array(deep, np.float32)
        depth = 0.5 + 0.5 * np.tanh(self.n(40.0, 3))
        img = self.col(deepc, 0.85 + 0.3 * depth)
        # ripples: a few wave trains, phase-warped by noise
        warp = 3.0 * self.n(6.0, 2)
        rip = np.zeros((self.H, self.W), np.float32)
        for k, (lam, amp) in enumerate([(2.1, 1.0), (1.3, 0.6), (3.7, 0.5)]):
            a = wind + (k - 1) * 0.45
            u = self.X * math.cos(a) + self.Y * math.sin(a)
            rip += amp * np.sin(u * 2 * math.pi / lam + warp * (1 + 0.3 * k))
        rip /= 2.1
        if self.mpp > 0.3:
            rip = cv2.GaussianBlur(rip, (0, 0), 0.7)
        img = img * (1 + 0.07 * rip[..., None])
        # sun glint: sparse bright crests, concentrated around a hot spot
        gx, gy = glint_x * self.W * self.mpp, glint_y * self.H * self.mpp
        d = np.hypot(self.X - gx, self.Y - gy) / (0.45 * max(self.W, self.H) * self.mpp)
        hot = np.exp(-d * d * 2.0)
        crest = np.clip((rip - 0.75) * 4.0, 0, 1) * np.clip(self.n(2.0, 2) - 0.3, 0, 1)
        hot = hot ** 2
        glint = (crest * hot * 1.1 + hot * 0.10)[..., None]
        return img + glint * np.array([0.95, 0.93, 0.85], np.float32)
