"""Swarm-level check of a broadphase change: end completion with Chipmunk's tree and its
spatial hash, per controller and robot count, from a sweep's trial files.

The broadphase changes only the order in which the same contacts are solved, so the two
indexes should give two samples of one distribution. This prints, per cell, each index's
end completion (mean +- std over seeds) and a two-sided Mann-Whitney U and Welch t-test of
the difference. The sweep behind docs/fidelity/physics.md:

    patchsort sweep --grid physics.broadphase=tree,hash --grid controller=seeker,proximal \\
        --grid robots=4,5 --trials 5 --seed-base 5 --steps 60000 --out results/broadphase_ab
    python studies/broadphase_ab.py results/broadphase_ab
"""

from __future__ import annotations

import argparse
import json
import statistics
from collections import defaultdict
from pathlib import Path

from scipy.stats import mannwhitneyu, ttest_ind


def end_completions(folder: Path) -> dict[tuple[str, int, str], list[float]]:
    """(controller, robots, broadphase) -> end completion (%) per stored trial."""
    out: dict[tuple[str, int, str], list[float]] = defaultdict(list)
    for path in sorted((folder / "trials").glob("*.json")):
        trial = json.loads(path.read_text())
        p = trial["params"]
        col = trial["columns"].index("completion")
        out[(p["controller"], int(p["robots"]), p["physics.broadphase"])].append(
            float(trial["rows"][-1][col]))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path, help="the sweep's results folder")
    folder = ap.parse_args().folder
    if not (folder / "trials").is_dir():
        ap.error(f"folder: {folder} holds no trials/ (run the sweep in the docstring)")
    ends = end_completions(folder)
    cells = sorted({(c, r) for c, r, _ in ends})
    print("| controller | robots | tree end | hash end | Mann-Whitney p | Welch p |")
    print("|---|---|---|---|---|---|")
    for c, r in cells:
        tree, hashed = ends.get((c, r, "tree"), []), ends.get((c, r, "hash"), [])
        if len(tree) < 2 or len(hashed) < 2:
            print(f"| {c} | {r} | {len(tree)} trials | {len(hashed)} trials | | |")
            continue
        mw = mannwhitneyu(tree, hashed, alternative="two-sided").pvalue
        wt = ttest_ind(tree, hashed, equal_var=False).pvalue
        fmt = [f"{statistics.mean(v):.1f} +- {statistics.stdev(v):.1f} % (n={len(v)})"
               for v in (tree, hashed)]
        print(f"| {c} | {r} | {fmt[0]} | {fmt[1]} | {mw:.2f} | {wt:.2f} |")


if __name__ == "__main__":
    main()
