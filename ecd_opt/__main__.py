"""``python -m ecd_opt``."""

import sys

from .cli.main import main

if __name__ == "__main__":  # not again in a spawned worker, which imports this as __mp_main__
    sys.exit(main())
