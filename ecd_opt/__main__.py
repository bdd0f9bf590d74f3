"""``python -m ecd_opt``."""

from ._console import console

if __name__ == "__main__":  # not again in a spawned worker, which imports this as __mp_main__
    console()
