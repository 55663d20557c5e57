"""``python -m swarmsmc`` is the ``swarmsmc`` command."""

import sys

from .cli import main

sys.exit(main())
