"""Film one robot's camera in a simulated trial, to drive ``patchsort drive`` with.

Writes ``OUT/frames/frame_00000.png``, ... (robot I's colour view, step by step),
``OUT/view.mkv`` (the same frames, lossless FFV1) and ``OUT/commands.csv`` (frame,
behaviour, forward, turn: what the simulation's controller of that robot did on each
frame). ``patchsort drive --camera OUT/frames --seed SEED --robot I`` then gives the same
commands off the simulator, as ``cut -d, -f1-4`` of its log shows against commands.csv.

Short run: python examples/robot_view.py --steps 10 --out /tmp/patchsort-robot-view --force
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from patchsort import Config
from patchsort.robot.record import record_view, write_folder, write_video


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--robot", type=int, default=0)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--force", action="store_true")
    args = p.parse_args()
    if args.steps < 1 or args.seed < 0:
        p.error("--steps must be >= 1 and --seed >= 0")
    rec = record_view(Config.paper(), args.seed, args.steps, args.robot)
    write_folder(rec.frames, args.out / "frames", force=args.force)
    write_video(rec.frames, args.out / "view.mkv", force=args.force)
    with (args.out / "commands.csv").open("w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["frame", "behaviour", "forward", "turn"])
        for k, ((fwd, turn), b) in enumerate(zip(rec.commands, rec.behaviours, strict=True)):
            w.writerow([k, b, repr(fwd), repr(turn)])
    print(f"{args.steps} frames of robot {args.robot} (seed {args.seed}) -> {args.out}/frames, "
          f"{args.out}/view.mkv; its commands -> {args.out}/commands.csv")


if __name__ == "__main__":
    main()
