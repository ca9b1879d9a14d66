"""Run the command-line interface, as in ``python -m landlab_avalanche example``."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
