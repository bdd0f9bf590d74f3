"""``python -m ecd_opt``."""

import sys

from .cli.main import main

sys.exit(main())
