"""Deterministic top-down scene rendering and the committed scenario suite (issue 3).

``render(layout, style, seed)`` draws an aerial observation and its ground truth;
``layouts/`` describes the six scenarios; ``python -m tools.scenes build`` writes them.
"""

from tools.scenes.layout import Item, Layout
from tools.scenes.renderer import render
from tools.scenes.style import Style, random_style

__all__ = ["Item", "Layout", "Style", "random_style", "render"]
