"""Sensitivity study: which paper-silent parameter does the paper's result hinge on?

Each cell changes one parameter the paper does not give (or gives in units it does not
define) from the faithful model (``T_E_60``: the defaults, the paper's t_e = 60 steps
spelled out), and is measured two ways, 3 robots, both controllers:

- completion from a random start, with ``patchsort sweep`` (one resumable store per cell
  under ``--out``; ``--trials`` seeds, ``--steps`` control steps);
- the stability benchmark (``patchsort.experiments.stability``): completion after 4,000
  steps from the sorted layout, ``--stability-seeds`` seeds.

The cells: the control period and robot speed (how far a robot moves between two looks at
BZ), the escape duration (the paper's 60 steps against the code's 6 with k = 0.5), the
colour-back-up thresholds (derived, against the code's 0.25 / 0.5) and sleeping bodies.

    python studies/sensitivity.py [--trials 10] [--steps 20000] [--stability-seeds 10]
        [--cells a,b] [--out results/sensitivity] [--docs docs/sensitivity]

Rerunning resumes every store (the sweeps' and the stability benchmark's). The table
(``--docs``/table.md, with sensitivity.png) is rebuilt from the stores alone.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Cell:
    """One variant of the defaults: its config overrides and what it stands for."""

    name: str
    sets: dict[str, Any]
    what: str


#: the study's base, spelled out so that the cells keep their meaning if a default moves:
#: the faithful model with the paper's t_e = 60 steps; the cells but the escape ones vary
#: one parameter from it
T_E_60 = {"controller.escape.duration": 60}

CELLS = (
    Cell("faithful", T_E_60, "the faithful model: the code's physics, robot and camera, the "
         "paper's t_e = 60 steps (12.9 s): the defaults"),
    Cell("speed_15", {**T_E_60, "robots.max_speed": 15.0}, "15 cm/s forward at 3/14 s per "
         "step (3.2 cm between two looks at BZ instead of 4.3)"),
    Cell("speed_10", {**T_E_60, "robots.max_speed": 10.0}, "10 cm/s forward at 3/14 s "
         "(2.1 cm)"),
    Cell("period_3_60", {**T_E_60, "physics.dt": 1.0 / 60.0},
         "20 cm/s at 3/60 s per step (1.0 cm), the code's commented-out 1/60 s physics "
         "step; every duration in steps is then 4.3x shorter in seconds"),
    Cell("testbed_60hz", {**T_E_60, "physics.dt": 1.0 / 60.0, "robots.max_speed": 58.33,
                          "robots.max_turn_rate": 4.26},
         "the code's interactive runner (PuckSwarmTest on the JBox2D testbed, 60 Hz by "
         "default) with the code's forces, which settle 2.92x faster at 1/60 s: 58 cm/s, "
         "2.9 cm per look, t_e = 60 steps = 3 s but up to 1.75 m"),
    Cell("escape_code", {"controller.escape.k": 0.5, "controller.escape.duration": 6},
         "the code's escape: k = 0.5, t_e = 6 steps (paper: 0.1, 60)"),
    Cell("t_e_6", {"controller.escape.duration": 6}, "the paper's k = 0.1 with the code's "
         "t_e = 6 steps (1.3 s)"),
    Cell("t_e_14", {"controller.escape.duration": 14}, "t_e = 14 steps (3.0 s): the "
         "paper's 60 steps if a step were 3/60 s"),
    Cell("tau_code", {**T_E_60, "controller.colour_back_up.tau_match": 0.25,
                      "controller.colour_back_up.tau_no_match": 0.5},
         "the code's thresholds 0.25 / 0.5 (derived: see the config reference)"),
    Cell("sleep", {**T_E_60, "physics.sleep_time": 0.5}, "bodies sleep as Box2D's default "
         "(0.5 s below 0.01 cm/s); the code turns sleeping off"),
)
CONTROLLERS = ("seeker", "proximal")


def _sets(sets: dict[str, Any]) -> list[str]:
    out = []
    for k, v in sets.items():
        out += ["--set", f"{k}={v!r}" if isinstance(v, float) else f"{k}={v}"]
    return out


def run_sweep(cell: Cell, out: Path, trials: int, steps: int, workers: int) -> None:
    """The cell's random-start trials through ``patchsort sweep`` (resumable)."""
    cmd = [sys.executable, "-m", "patchsort", "sweep", "--grid",
           f"controller={','.join(CONTROLLERS)}", *_sets({"robots.count": 3, **cell.sets}),
           "--trials", str(trials),
           "--steps", str(steps), "--workers", str(workers), "--out", str(out / cell.name),
           "--quiet"]
    print(" ".join(cmd[2:]), file=sys.stderr, flush=True)
    subprocess.run(cmd, check=True)


def run_stability(cell: Cell, out: Path, seeds: int, workers: int) -> None:
    """The cell's sorted-start trials through ``patchsort bench --stability`` (3 robots, 4,000
    steps; a resumable store whose ``stability.json`` the report reads)."""
    cmd = [sys.executable, "-m", "patchsort", "bench", "--stability", "--controllers",
           ",".join(CONTROLLERS), *_sets(cell.sets), "--seeds", str(seeds), "--workers",
           str(workers), "--out", str(out / f"{cell.name}_stability"), "--quiet"]
    print(" ".join(cmd[2:]), file=sys.stderr, flush=True)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def read_cell(cell: Cell, out: Path) -> dict[str, dict[str, float]]:
    """Per controller: end mean/std/CI, trials that reached 100 %, and stability mean."""
    rows: dict[str, dict[str, float]] = {}
    summary = out / cell.name / "summary.csv"
    if summary.is_file():
        with summary.open() as fh:
            for r in csv.DictReader(fh):
                rows[r["controller"]] = {k: float(r[k]) for k in
                                         ("final_mean", "final_std", "final_ci_low",
                                          "final_ci_high", "reached_100", "trials",
                                          "half_mean")}
    stab = out / f"{cell.name}_stability" / "stability.json"
    if stab.is_file():
        data = json.loads(stab.read_text())
        for c, s in data["controllers"].items():
            rows.setdefault(c, {})["stability"] = s["completion"]["mean"]
            rows[c]["stability_min"] = s["completion"]["min"]
    return rows


def write_report(cells: list[Cell], out: Path, docs: Path, steps: int) -> None:
    """report.md and sensitivity.png from the stores alone."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    docs.mkdir(parents=True, exist_ok=True)
    data = {c.name: read_cell(c, out) for c in cells}
    lines = ["# Sensitivity of the paper's result to paper-silent parameters", "",
             f"3 robots. Random start: {steps:,} control steps (`patchsort sweep`); mean "
             "+- std at the end, 95 % CI of the mean, and trials whose completion reached "
             "100 % at some logged step. Sorted start: completion after 4,000 steps "
             "(the stability benchmark), mean (min). Rebuild with "
             "`python studies/sensitivity.py`.", "",
             "| cell | what | SEEKER end | SEEKER 95 % CI | SEEKER reached 100 % | PROXIMAL "
             "end | SEEKER sorted start | PROXIMAL sorted start |",
             "|---|---|---|---|---|---|---|---|"]
    for c in cells:
        s, p = data[c.name].get("seeker", {}), data[c.name].get("proximal", {})

        def end(r: dict[str, float]) -> str:
            return f"{r['final_mean']:.1f} +- {r['final_std']:.1f} %" if "final_mean" in r else "-"

        def stab(r: dict[str, float]) -> str:
            return (f"{r['stability']:.1f} % ({r['stability_min']:.0f})" if "stability" in r
                    else "-")

        ci = (f"{s['final_ci_low']:.1f}-{s['final_ci_high']:.1f}" if "final_ci_low" in s
              else "-")
        hit = f"{s['reached_100']:.0f} of {s['trials']:.0f}" if "reached_100" in s else "-"
        lines.append(f"| {c.name} | {c.what} | {end(s)} | {ci} | {hit} | {end(p)} | "
                     f"{stab(s)} | {stab(p)} |")
    (docs / "table.md").write_text("\n".join(lines) + "\n")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    x = range(len(cells))
    for ax, key, title in ((axes[0], "final_mean", f"random start, step {steps:,}"),
                           (axes[1], "stability", "sorted start, step 4,000")):
        for k, ctrl in enumerate(CONTROLLERS):
            vals = [data[c.name].get(ctrl, {}).get(key, float("nan")) for c in cells]
            err = ([data[c.name].get(ctrl, {}).get("final_std", 0.0) for c in cells]
                   if key == "final_mean" else None)
            ax.bar([i + 0.4 * k - 0.2 for i in x], vals, 0.4, yerr=err, label=ctrl,
                   capsize=3)
        ax.set_xticks(list(x), [c.name for c in cells], rotation=30, ha="right")
        ax.set_title(title)
        ax.set_ylim(0, 105)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("completion, %")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(docs / "sensitivity.png", dpi=110)
    print("\n".join(lines))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--stability-seeds", type=int, default=10)
    ap.add_argument("--cells", default=",".join(c.name for c in CELLS))
    ap.add_argument("--sweep-cells", default=None,
                    help="cells whose random-start sweep runs (default: --cells)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="results/sensitivity")
    ap.add_argument("--docs", default="docs/sensitivity")
    ap.add_argument("--report-only", action="store_true")
    a = ap.parse_args()
    names = a.cells.split(",")
    sweep_names = a.sweep_cells.split(",") if a.sweep_cells else names
    unknown = sorted((set(names) | set(sweep_names)) - {c.name for c in CELLS})
    if unknown:
        print(f"error: --cells: unknown {', '.join(unknown)} (choose from "
              f"{', '.join(c.name for c in CELLS)})", file=sys.stderr)
        return 2
    cells = [c for c in CELLS if c.name in names]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if not a.report_only:
        for cell in cells:  # the cheap sorted-start runs of every cell first
            run_stability(cell, out, a.stability_seeds, a.workers)
            write_report(cells, out, Path(a.docs), a.steps)
        for cell in (c for c in cells if c.name in sweep_names):
            run_sweep(cell, out, a.trials, a.steps, a.workers)
            write_report(cells, out, Path(a.docs), a.steps)
    write_report(cells, out, Path(a.docs), a.steps)
    return 0


if __name__ == "__main__":
    sys.exit(main())
