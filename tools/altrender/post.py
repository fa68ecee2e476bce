"""Camera / atmosphere model applied to the clean render."""
import cv2
import numpy as np


def camera(img, rng, mpp, strength=1.0):
    H, W, _ = img.shape
    x = img.astype(np.float32)
    # white balance / colour cast
    wb = 1 + rng.normal(0, 0.045 * strength, 3)
    x *= wb[None, None, :] / wb.mean()
    # haze (adds a bluish-grey veil)
    haze = rng.uniform(0.0, 0.10) * strength
    x = x * (1 - haze) + haze * np.array([0.72, 0.76, 0.82], np.float32)
    # exposure, contrast, gamma
    x = (x - 0.45) * rng.uniform(0.88, 1.15) + 0.45 + rng.normal(0, 0.03 * strength)
    x = np.clip(x, 0, 1) ** rng.uniform(0.9, 1.1)
    # vignetting
    yy, xx = np.mgrid[0:H, 0:W].astype(np.float32)
    r2 = ((xx - W / 2) / (W / 2)) ** 2 + ((yy - H / 2) / (H / 2)) ** 2
    x *= (1 - rng.uniform(0.05, 0.22) * strength * r2 / 2)[..., None]
    # optics blur
    sig = rng.uniform(0.35, 0.9)
    x = cv2.GaussianBlur(x, (0, 0), sig)
    # sensor noise: luminance + a little chroma
    x += rng.normal(0, rng.uniform(0.004, 0.014), (H, W, 1)).astype(np.float32)
    x += rng.normal(0, 0.004, (H, W, 3)).astype(np.float32)
    u8 = (np.clip(x, 0, 1) * 255 + 0.5).astype(np.uint8)
    # JPEG round trip (compression blocking / ringing)
    q = int(rng.integers(62, 92))
    ok, enc = cv2.imencode(".jpg", cv2.cvtColor(u8, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, q])
    u8 = cv2.cvtColor(cv2.imdecode(enc, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    return u8
