"""``python -m steingrasp.cli``: the same as the ``steingrasp`` command."""

import sys

from . import main

sys.exit(main())
