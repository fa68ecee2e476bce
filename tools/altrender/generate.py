"""Scene -> layout -> render -> camera -> files."""
import zlib

import numpy as np

from .core import Scene
from .output import write
from .post import camera
from .render import Renderer
from .scenes import BUILDERS, DEFAULTS, LOOKS

SCENES = list(DEFAULTS) + ["random"]
ORIGINS = {"campus": (52.2053, 0.1218, 12.0), "collapsed_mall": (41.0151, 28.9795, 40.0),
           "depot": (51.9244, 4.4777, 2.0), "harbour": (60.1699, 24.9384, 3.0),
           "highway_crash": (48.1351, 11.5820, 519.0), "orchard_solar": (38.7223, -9.1393, 60.0),
           "random": (47.3977, 8.5456, 488.0)}


def generate(name, out_dir, seed=1, mpp=None):
    rng = np.random.default_rng([int(seed), zlib.crc32(name.encode())])
    if name == "random":
        d_mpp = float(np.round(rng.uniform(0.05, 0.5), 3))
        W, H = int(rng.integers(500, 1201)), int(rng.integers(500, 1201))
    else:
        d_mpp, W, H = DEFAULTS[name]
    if mpp:
        # keep the scene's ground extent, within the 500..1200 px image limits
        ext_w, ext_h = W * d_mpp, H * d_mpp
        W = int(min(1200, max(500, round(ext_w / mpp))))
        H = int(min(1200, max(500, round(ext_h / mpp))))
        d_mpp = float(mpp)
    look = dict(LOOKS.get(name, {}))
    S = Scene(name, W, H, d_mpp, rng, look)
    homes = BUILDERS[name](S)
    img = Renderer(S).render()
    u8 = camera(img, rng, S.mpp)
    lat, lon, alt = ORIGINS[name]
    georef = {"lat": round(lat + rng.uniform(-0.01, 0.01), 6), "lon": round(lon + rng.uniform(-0.01, 0.01), 6),
              "alt_m": alt, "heading_deg": 0}
    homes = [(float(x), float(y)) for x, y in homes]
    return write(S, u8, homes, out_dir, rng, georef)
