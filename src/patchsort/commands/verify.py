"""``patchsort verify DIR``: check a results folder, one line per problem; changes nothing.

Exit status 0 when every stored trial checks, 1 when a problem is found, 2 when DIR is not
a results folder. See ``patchsort.experiments.integrity`` for what is checked.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from patchsort.experiments.integrity import verify_store

HELP = ("check every trial file of a results folder: format, checksum, key, config and rows "
        "complete; exit 1 if a problem is found")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("folder", metavar="DIR", help="a folder written by reproduce or sweep")


def run(args: argparse.Namespace) -> int:
    root = Path(args.folder)
    found = verify_store(root)
    for line in found.problems:
        print(line)
    for line in found.notes:
        print(f"note: {line}")
    n = len(found.problems)
    verdict = "no problems" if not n else f"{n} problem{'s' if n != 1 else ''}"
    print(f"verify: {root}: {found.checked} of {found.tasks} trials stored and checked; "
          f"{verdict}")
    return 0 if found.clean else 1
