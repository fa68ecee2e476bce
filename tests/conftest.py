"""Shared fixtures; factories live in tests/factories.py as plain functions."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
