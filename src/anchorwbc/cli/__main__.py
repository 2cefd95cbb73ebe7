"""``python -m anchorwbc.cli``."""

import sys

from anchorwbc.cli import main

sys.exit(main())
