#!/usr/bin/env python3
"""Runs the dense-packing benchmark in ballast and in LIGGGHTS on this machine
and prints both side by side: particle-steps/s on 1 and 2 processes/threads,
settled coordination number and solid fraction of the slab 0.2 m < z < 0.5 m.

Usage: python3 bench/compare.py   (from the repository root; needs `liggghts`
and, for 2 processes, `mpirun` from openmpi-bin)."""
import math
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
CELL = 0.88


def slab_fraction(dump, z0=0.2, z1=0.5):
    """Solid fraction of the slab from a LIGGGHTS custom dump (id x y z radius)."""
    with open(dump) as f:
        lines = f.read().splitlines()
    start = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS")) + 1
    solid = 0.0

    def below(r, h):
        h = min(max(h, 0.0), 2.0 * r)
        return math.pi * h * h * (3.0 * r - h) / 3.0

    for line in lines[start:]:
        _, x, y, z, r = line.split()[:5]
        z, r = float(z), float(r)
        solid += below(r, z1 - (z - r)) - below(r, z0 - (z - r))
    return solid / (CELL * CELL * (z1 - z0))


def liggghts(np):
    log = os.path.join(HERE, f"liggghts_{np}.log")
    cmd = ["liggghts", "-in", "in.bench", "-log", log]
    if np > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np)] + cmd
    subprocess.run(cmd, cwd=HERE, check=True, stdout=subprocess.DEVNULL)
    text = open(log).read()
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", text)
    seconds, _, steps, atoms = loops[-1]
    rate = int(steps) * int(atoms) / float(seconds)
    # coordination: the last thermo line before the timed run
    thermo = re.findall(r"^\s*200000\s+\d+\s+\S+\s+(\S+)", text, re.M)
    coordination = float(thermo[0]) if thermo else float("nan")
    return rate, coordination


def main():
    subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    exe = os.path.join(ROOT, "target", "release", "ballast")
    subprocess.run([exe, "bench", "--export-lammps", os.path.join(HERE, "init.data")], check=True)
    ours = subprocess.run([exe, "bench"], check=True, capture_output=True, text=True).stdout
    print("ballast:\n" + ours)
    rows = []
    for np in (1, 2):
        rate, coordination = liggghts(np)
        rows.append((np, rate, coordination))
    fraction = slab_fraction(os.path.join(HERE, "settled.dump"))
    print("LIGGGHTS 3.8:")
    for np, rate, coordination in rows:
        print(f"{np} process(es): {rate / 1e6:.3f} M particle-steps/s, settled coordination {coordination:.3f}")
    print(f"solid fraction of the slab 0.2 m < z < 0.5 m: {fraction:.4f}")


if __name__ == "__main__":
    sys.exit(main())
