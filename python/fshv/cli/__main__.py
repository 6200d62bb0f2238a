"""``python -m fshv.cli``: the ``fshv`` command."""

import sys

from .app import main

sys.exit(main())
