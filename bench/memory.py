#!/usr/bin/env python3
"""Measures what one more particle of the dense-packing benchmark costs in
memory: `ballast bench` settles the benchmark's bed on 1 × 1 periodic cells
(10 000 spheres) and on TILES × TILES cells (the same bed, TILES² times the
spheres), each in a fresh process, and the difference of the two processes'
memory divided by the difference of their sphere counts is the cost per
particle. What does not grow with the bed (the program's code mapped from
its file, thread stacks, the allocator's own reserves) cancels out; at
10 000 spheres that fixed part is nearly a third of the process's resident
memory above its start.

Both runs settle for the same number of steps (default 200 000, as the
benchmark does), so both beds hold the same number of contacts per sphere.

Usage: python3 bench/memory.py [TILES] [SETTLE_STEPS]   (from the repository
root; default 2 tiles, 200 000 steps: about 15 minutes on 2 cores)."""
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
MIB = 1048576.0

# (label, pattern of the report line holding the figure in MiB, worlds held)
FIGURES = [
    ("resident, one world", r"^resident memory after settling \(one world\): ([0-9.]+) MiB", 1),
    ("anonymous, one world", r"anonymous \(without the program's code\): ([0-9.]+) MiB", 1),
    ("peak resident, two worlds", r"^peak resident memory: [0-9.]+ MiB, ([0-9.]+) MiB above", 2),
    ("anonymous, two worlds", r"^anonymous memory with two worlds held: ([0-9.]+) MiB", 2),
]


def bench(exe, tiles, settle_steps):
    """Runs `ballast bench` on `tiles` × `tiles` cells; returns its report's text."""
    cmd = [exe, "bench", "--tiles", str(tiles), "--settle-steps", str(settle_steps),
           "--timed-steps", "1000", "--repeats", "1", "--threads", "2"]
    print(" ".join(cmd), flush=True)
    return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout


def figure(text, pattern):
    """The figure of `pattern` in a report, bytes."""
    m = re.search(pattern, text, re.M)
    if not m:
        sys.exit(f"no line matching {pattern!r} in the report:\n{text}")
    return float(m.group(1)) * MIB


def main():
    tiles = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    settle_steps = int(sys.argv[2]) if len(sys.argv) > 2 else 200000
    if tiles < 2:
        sys.exit("TILES must be at least 2: the larger bed is compared with the 1 x 1 one")
    subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    exe = os.path.join(ROOT, "target", "release", "ballast")
    reports = [bench(exe, t, settle_steps) for t in (1, tiles)]
    spheres = [int(re.search(r"^dense packing: (\d+) spheres", r, re.M).group(1)) for r in reports]
    world = [float(re.search(r"^world memory: (\d+) bytes", r, re.M).group(1)) for r in reports]
    added = spheres[1] - spheres[0]
    print(f"\nspheres: {spheres[0]} and {spheres[1]}; world heap {world[0]:.0f} and "
          f"{world[1]:.0f} bytes per particle")
    print(f"{'memory above the start':<28}{spheres[0]:>10}{spheres[1]:>10}   per added particle")
    for label, pattern, worlds in FIGURES:
        small, large = (figure(r, pattern) for r in reports)
        slope = (large - small) / added / worlds
        print(f"{label:<28}{small / MIB:>8.1f} M{large / MIB:>8.1f} M   {slope:6.0f} bytes"
              + (" per world" if worlds > 1 else ""))


if __name__ == "__main__":
    main()
