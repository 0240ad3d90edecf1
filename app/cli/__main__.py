"""``python -m app.cli``: the ``vdc-lab`` command."""

import sys

from app.cli import main

sys.exit(main())
