"""``python -m auvsim.experiment ...`` (see :mod:`auvsim.experiment.cli`)."""

import sys

from auvsim.experiment.cli import main

if __name__ == "__main__":
    sys.exit(main())
