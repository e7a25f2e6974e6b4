"""``python -m ffplan``."""

import sys

from ffplan.cli import main

sys.exit(main())
