#!/usr/bin/env python3
"""Interleaved timing of whole commands, for noisy shared machines.

Usage: scripts/ab_time.py N CMD1 CMD2 ...  runs each command once per round,
N rounds (after one warm-up each), and prints the median, quartiles and
minimum in ms. Interleaving makes load that drifts during the run hit every
command alike, which back-to-back hyperfine runs do not. The times include
starting a shell (about 1 ms here); compare commands, not absolute values.
"""
import subprocess, sys, time, statistics, os
n = int(sys.argv[1]); cmds = sys.argv[2:]
times = {c: [] for c in cmds}
for c in cmds:  # warm-up
    subprocess.run(c, shell=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
for i in range(n):
    for c in cmds:
        t = time.perf_counter()
        subprocess.run(c, shell=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times[c].append((time.perf_counter() - t) * 1e3)
for c in cmds:
    q = statistics.quantiles(times[c], n=4)
    print(f"median {statistics.median(times[c]):7.2f} ms  (p25 {q[0]:.2f}, p75 {q[2]:.2f}, min {min(times[c]):.2f})  {c}")
