"""``python -m racooper_sumo.cli``: the console script ``racooper-sumo``."""

import sys

from racooper_sumo.cli import main

sys.exit(main())
