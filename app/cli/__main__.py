"""`python -m app.cli ARGS...`: the `seam` command (./editor runs it so)."""

import sys

from app.cli import main

sys.exit(main())
