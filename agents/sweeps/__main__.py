"""``python -m agents.sweeps``: see ``agents.sweeps.cli``."""

import sys

from .cli import main

sys.exit(main())
