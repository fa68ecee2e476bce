"""``python -m app.scenes build [--check] [NAME...]``."""

import sys

from app.scenes.build import main

sys.exit(main())
