"""``python -m skyroute``: the ``skyroute`` command line."""

import sys

from skyroute.cli import main

sys.exit(main())
