"""``python -m rpfc``: the ``rpfc`` command (:func:`rpfc.cli.main`), for an environment
whose scripts folder is not on ``PATH``."""

from __future__ import annotations

import sys

from rpfc.cli import main

if __name__ == "__main__":
    sys.exit(main())
