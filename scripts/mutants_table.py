#!/usr/bin/env python3
"""Per-file table of a cargo-mutants run: scripts/mutants_table.py OUTCOMES.json...

Reads one or more mutants.out/outcomes.json (e.g. the shards of one run) and
prints, per source file, the viable mutants (caught + missed + timeouts), the
caught, missed, timeouts and unviable, and the caught share of the viable
mutants, with timeouts counted as caught (cargo-mutants' "detected") and not.
A mutant seen in several files counts once, with its last outcome.
"""
import collections
import json
import sys

outcome = {}
for path in sys.argv[1:]:
    for o in json.load(open(path))["outcomes"]:
        mutant = o["scenario"]
        if not isinstance(mutant, dict):
            continue  # the baseline
        m = mutant["Mutant"]
        outcome[m["name"]] = (m["file"], o["summary"])

rows = collections.defaultdict(collections.Counter)
for file, summary in outcome.values():
    rows[file][summary] += 1
    rows["total"][summary] += 1

print("| file | viable | caught | missed | timeout | unviable | caught % | caught+timeout % |")
print("|---|---:|---:|---:|---:|---:|---:|---:|")
for file in sorted(rows, key=lambda f: (f == "total", f)):
    c = rows[file]
    caught, missed, timeout = c["CaughtMutant"], c["MissedMutant"], c["Timeout"]
    viable = caught + missed + timeout
    share = lambda n: f"{100.0 * n / viable:.1f}" if viable else "-"
    name = f"**{file}**" if file == "total" else f"`{file}`"
    print(f"| {name} | {viable} | {caught} | {missed} | {timeout} | {c['Unviable']} "
          f"| {share(caught)} | {share(caught + timeout)} |")
