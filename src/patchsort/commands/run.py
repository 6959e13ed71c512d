"""``patchsort run``: one seeded trial, its metrics log and final state written to a folder."""

from __future__ import annotations

import argparse
from pathlib import Path

from tqdm import tqdm

from patchsort.commands.common import add_config_flags, config_from_args
from patchsort.outputs import atomic_write, csv_text, json_text, prepare_out_dir
from patchsort.simulation import Simulation

HELP = "run one seeded trial and write config.toml, metrics.csv and final_state.json"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config_flags(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--force", action="store_true", help="write into a non-empty folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    config = config_from_args(args)
    out = Path(args.out)
    sim = Simulation(config)  # validates everything (controller name included) first
    prepare_out_dir(out, args.force)
    atomic_write(out / "config.toml", config.to_toml())
    steps = config.experiment.steps
    chunk = max(1, min(1000, steps // 100 or 1))
    with tqdm(total=steps, unit="step", disable=args.quiet or None, desc="run") as bar:
        done = 0
        while done < steps:
            n = min(chunk, steps - done)
            sim.step(n)
            done += n
            bar.update(n)
    atomic_write(out / "metrics.csv", csv_text(sim.metrics_columns(), sim.log))
    atomic_write(out / "final_state.json", json_text(sim.final_state()))
    last = sim.log[-1]
    print(f"step {int(last[0])}: completion {last[1]:.1f} %, {int(last[2])} clusters -> {out}")
    return 0
