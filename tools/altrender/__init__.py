"""altrender: an independent procedural top-down aerial scene renderer for evaluation."""
from .generate import SCENES, generate  # noqa: F401
