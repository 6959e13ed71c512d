#!/usr/bin/python3
"""Reference speed of a C++ peer: Enki 2, a fast 2D robot simulator.

Builds a world like the paper's (177 x 111 table, 30 pucks of 6.3 cm, N robots
with cameras) in Enki and reports its steps per second, so our own figures can
be read side by side in one run.

Needs Debian's Enki bindings (the module ``pyenki``), which live in the system Python:
    sudo apt-get install python3-enki2
Run with the system interpreter (``patchsort bench`` finds one that imports pyenki):
    /usr/bin/python3 src/patchsort/data/enki_peer.py --robots 3 --steps 20000
It ships inside the package, so an installed patchsort has it too
(``patchsort.bench.peer.enki_script`` says where), yet stands alone: the interpreter that
runs it has pyenki, not patchsort.

Enki's e-puck camera is a 60-pixel line scan, not a 160 x 120 fisheye image,
so this is a floor for what a 2D simulator with a camera costs, not the same work.
"""
from __future__ import annotations

import argparse
import random
import time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=3)
    parser.add_argument("--pucks", type=int, default=30)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--dt", type=float, default=3 / 14, help="seconds per step")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()

    import pyenki

    rng = random.Random(args.seed)
    world = pyenki.World(177, 111, pyenki.Color(0.5, 0.5, 0.5))
    colours = [pyenki.Color(1, 0, 0), pyenki.Color(0, 1, 0), pyenki.Color(1, 0, 1)]
    for i in range(args.pucks):
        puck = pyenki.CircularObject(3.15, 0.6, 10, colours[i % 3])
        puck.pos = (rng.uniform(10, 167), rng.uniform(10, 101))
        world.addObject(puck)
    robots = []
    for _ in range(args.robots):
        robot = pyenki.EPuck()
        robot.pos = (rng.uniform(10, 167), rng.uniform(10, 101))
        robot.angle = rng.uniform(0, 6.283)
        robot.leftSpeed = robot.rightSpeed = 10
        world.addObject(robot)
        robots.append(robot)

    start = time.perf_counter()
    pixels = 0
    for _ in range(args.steps):
        world.step(args.dt, 3)
        for robot in robots:
            image = robot.cameraImage
            pixels += len(image)
            # a trivial reaction so the camera is read and used
            left = sum(c.r for c in image[:30])
            right = sum(c.r for c in image[30:])
            robot.leftSpeed, robot.rightSpeed = (10, 5) if left > right else (5, 10)
    wall = time.perf_counter() - start
    print(f"enki robots={args.robots} pucks={args.pucks} steps={args.steps} "
          f"wall_s={wall:.3f} steps_per_s={args.steps / wall:.1f} "
          f"robot_frames_per_s={args.steps * args.robots / wall:.1f} pixels_per_frame=60")


if __name__ == "__main__":
    main()
