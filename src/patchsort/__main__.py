"""``python -m patchsort``: the same as the ``patchsort`` command."""

from __future__ import annotations

import sys

from patchsort.cli import main

if __name__ == "__main__":
    sys.exit(main())
