"""Deterministic top-down scene rendering and the committed scenario suite (issue 3).

``render(layout, style, seed)`` draws an aerial observation and its ground truth;
``layouts/`` describes the six scenarios; ``python -m app.scenes build`` writes them.
"""

from app.scenes.layout import Item, Layout
from app.scenes.renderer import render
from app.scenes.style import Style, random_style

__all__ = ["Item", "Layout", "Style", "random_style", "render"]
