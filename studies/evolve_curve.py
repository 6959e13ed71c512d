"""Fitness per generation of a ``patchsort evolve`` run: the best and mean genome's fitness
and CMA-ES's step size, as a figure and a table (the learning curve of docs/learning).

    python studies/evolve_curve.py results/evolve --out docs/learning/evolve
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_generations(run: Path) -> list[dict]:
    """The run's generation records (``generations/NNNN.json``), in order."""
    files = sorted((run / "generations").glob("[0-9][0-9][0-9][0-9].json"))
    if not files:
        sys.exit(f"error: {run}: no generations/NNNN.json (not a patchsort evolve folder)")
    return [json.loads(f.read_text()) for f in files]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="the evolve run folder (its --out)")
    ap.add_argument("--out", type=Path, required=True, help="folder for curve.png / curve.csv")
    args = ap.parse_args()
    gens = read_generations(args.run)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = [(int(g["generation"]), float(g["best_fitness"]), float(g["mean_fitness"]),
             float(g["sigma"])) for g in gens]
    lines = ["generation,best_fitness,mean_fitness,sigma"]
    lines += [f"{n},{b:.4f},{m:.4f},{s:.5f}" for n, b, m, s in rows]
    (args.out / "curve.csv").write_text("\n".join(lines) + "\n")
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot([r[0] for r in rows], [r[1] for r in rows], label="best genome")
    ax.plot([r[0] for r in rows], [r[2] for r in rows], label="mean of the population")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness (time-weighted completion, %)")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out / "curve.png", dpi=110)
    best = max(rows, key=lambda r: r[1])
    print(f"{len(rows)} generations; best {best[1]:.2f} at generation {best[0]}; "
          f"mean {rows[0][2]:.2f} -> {rows[-1][2]:.2f} -> {args.out}")


if __name__ == "__main__":
    main()
