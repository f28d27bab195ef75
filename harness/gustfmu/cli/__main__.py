"""``python -m gustfmu.cli``."""

import sys

from .main import main

sys.exit(main())
