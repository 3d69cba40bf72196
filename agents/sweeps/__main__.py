"""``python -m softenvs.agents.sweeps``: see ``softenvs.agents.sweeps.cli``."""

import sys

from .cli import main

sys.exit(main())
