"""``python -m pipeline.cli`` = the ``rgtops`` console script."""
import sys

from pipeline.cli import main

sys.exit(main())
