"""``python -m tools.scenes build [--check] [NAME...]``."""

import sys

from tools.scenes.build import main

sys.exit(main())
