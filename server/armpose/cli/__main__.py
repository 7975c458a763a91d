"""``python -m armpose.cli``."""

import sys

from armpose.cli import main

sys.exit(main())
