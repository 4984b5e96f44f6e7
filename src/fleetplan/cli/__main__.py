"""``python -m fleetplan.cli``: the command line."""

import sys

from fleetplan.cli import main

sys.exit(main())
