"""The real Dubai tile the perception tests read, and the mark that skips them where ``../shared/data/real`` is
not beside the checkout."""

import pytest

from app.perception.realdata import real_root

REAL_TILE = real_root() / "dubai" / "tile1"
needs_real = pytest.mark.skipif(not (REAL_TILE / "images" / "image_part_001.jpg").is_file(),
                                reason="real imagery (../shared/data/real) not beside this checkout")
