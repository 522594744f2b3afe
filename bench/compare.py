#!/usr/bin/env python3
"""Runs the dense-packing benchmark in ballast and in LIGGGHTS on this machine
and prints both side by side: particle-steps/s on 1 and 2 threads/processes,
settled coordination number and solid fraction of the slab 0.2 m < z < 0.5 m.

Each code settles once and saves its settled state (ballast a checkpoint,
LIGGGHTS a restart file with its contact histories). The timed runs of
10 000 steps then alternate between the two codes, round after round, so
that both see the same machine: on a shared virtual machine the speed of
the same binary drifts by tens of percent within minutes, and two codes
timed ten minutes apart would compare the machine's moods, not the codes.
Each round gives a ratio; the median ratio is the result.

Usage: python3 bench/compare.py [ROUNDS]   (from the repository root, default
5 rounds; needs `liggghts` and, for 2 processes, `mpirun` from openmpi-bin)."""
import math
import os
import re
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
CELL = 0.88
THREADS = (1, 2)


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


def liggghts(script, np, log):
    """Runs a LIGGGHTS input on `np` processes; returns its log's text."""
    cmd = ["liggghts", "-in", script, "-log", log]
    if np > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np)] + cmd
    subprocess.run(cmd, cwd=HERE, check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(HERE, log)) as f:
        return f.read()


def liggghts_rate(text):
    """Particle-steps/s of the last run in a LIGGGHTS log."""
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms", text)
    seconds, steps, atoms = loops[-1]
    return int(steps) * int(atoms) / float(seconds)


def ballast(exe, threads, ckpt, timed_steps=10000):
    """Runs `ballast bench` once; returns its report's text."""
    cmd = [exe, "bench", "--settled", ckpt, "--timed-steps", str(timed_steps), "--repeats", "1",
           "--threads", str(threads)]
    return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout


def ballast_rate(text, threads):
    """Particle-steps/s of `threads` threads in a ballast bench report."""
    m = re.search(rf"^{threads} thread\(s\): ([0-9.]+) M particle-steps/s", text, re.M)
    return float(m.group(1)) * 1e6


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    exe = os.path.join(ROOT, "target", "release", "ballast")
    ckpt = os.path.join(HERE, "settled.ckpt")
    subprocess.run([exe, "bench", "--export-lammps", os.path.join(HERE, "init.data")], check=True)
    if os.path.exists(ckpt):
        os.remove(ckpt)
    # the fresh settle: its report has the settled packing and the memory after settling
    settle = ballast(exe, max(THREADS), ckpt, timed_steps=100)
    print("ballast, fresh settle (then 100 steps timed):\n" + settle)
    text = liggghts("in.settle", max(THREADS), "liggghts_settle.log")
    thermo = re.findall(r"^\s*200000\s+\d+\s+\S+\s+(\S+)", text, re.M)
    coordination = float(thermo[0]) if thermo else float("nan")
    fraction = slab_fraction(os.path.join(HERE, "settled.dump"))
    print(f"LIGGGHTS 3.8, settled on {max(THREADS)} processes: coordination {coordination:.3f}, "
          f"solid fraction of the slab 0.2 m < z < 0.5 m: {fraction:.4f}\n")

    ratios = {t: [] for t in THREADS}
    rates = {t: ([], []) for t in THREADS}
    print("round  threads  ballast M/s  LIGGGHTS M/s  ratio")
    for r in range(1, rounds + 1):
        for t in THREADS:
            ours = ballast_rate(ballast(exe, t, ckpt), t)
            theirs = liggghts_rate(liggghts("in.timed", t, f"liggghts_{t}.log"))
            rates[t][0].append(ours)
            rates[t][1].append(theirs)
            ratios[t].append(ours / theirs)
            print(f"{r:5d}  {t:7d}  {ours / 1e6:11.3f}  {theirs / 1e6:12.3f}  {ours / theirs:5.2f}", flush=True)
    print()
    for t in THREADS:
        ours, theirs = rates[t]
        print(f"{t} thread(s)/process(es): ballast median {statistics.median(ours) / 1e6:.3f} M, "
              f"LIGGGHTS median {statistics.median(theirs) / 1e6:.3f} M; ratio median "
              f"{statistics.median(ratios[t]):.2f} (range {min(ratios[t]):.2f} to {max(ratios[t]):.2f})")


if __name__ == "__main__":
    sys.exit(main())
