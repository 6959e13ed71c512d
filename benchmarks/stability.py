"""Stability benchmark: from the sorted layout, completion after N steps and which behaviour
takes pucks out of clusters (see ``patchsort.experiments.stability`` and
``patchsort.experiments.damage``).

    python benchmarks/stability.py [--seeds 10] [--steps 4000] [--robots 3]
        [--controllers seeker,proximal] [--set FIELD=VALUE ...] [--workers 2]
        [--layout sorted] [--robot-placement clear|random] [--out FILE.json]

The same as ``patchsort bench --stability``.
"""

from __future__ import annotations

import sys

from patchsort.experiments.stability import main

if __name__ == "__main__":
    sys.exit(main())
