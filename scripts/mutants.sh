#!/usr/bin/env bash
# Mutation testing of the core's src/sim/ and src/scenario/
# (core/src/sim, core/src/scenario) with cargo-mutants
# (`cargo install cargo-mutants`). Not part of CI or `cargo test`.
#
# The simulator lives in its own crate, `intertrack-core` (core/), with no
# GPU, window or terminal code, so cargo-mutants runs on that package
# directly: a mutant rebuilds the core and its one integration-test binary
# (core/tests/integration: accuracy, closed_form, properties, fuzz_corpus,
# digital_metrics, solver_stats, disturbance_rate, event_location, limits,
# robot and reference_selftest, plus the core's unit tests and doctests),
# not wgpu, egui and the app's test binaries. (Until the tests moved there it
# built a harness crate of copies of src/sim, src/scenario and those tests.)
# Left out: the app's tests (tests/app, tests/gui: the CLI, atlas, Monte
# Carlo, renderer and app), which need the whole crate; so the caught share
# is a lower bound for the whole suite's.
#
# Usage: scripts/mutants.sh [cargo-mutants arguments...]
#   e.g. scripts/mutants.sh --list
#        scripts/mutants.sh -j 1 --timeout-multiplier 3 -f core/src/sim/theorem.rs
#        scripts/mutants.sh -j 1 --timeout-multiplier 3 --shard 0/3 --sharding round-robin
#   then scripts/mutants_table.py target/mutants/mutants.out/outcomes.json
# Arguments replace the defaults (-j 1 --timeout-multiplier 3). The package
# (intertrack-core) is always given; the files core/src/sim/** and
# core/src/scenario/** are the scope unless the arguments name files
# (-f/--file, paths from the repository root).
# Environment: MUTANTS_OUT (default target/mutants) is where results go:
# MUTANTS_OUT/mutants.out/ (outcomes.json, caught.txt, missed.txt, ...).
# The tree is copied without what .gitignore names (target/ among it), so
# the copy builds the core's dependencies once, then one mutant at a time.
# Without arguments it runs every mutant, one build at a time, with a
# timeout of 3x the baseline test time. `cargo test` runs the unit tests,
# the integration tests and then the doctests, each only if the ones before
# passed, so the doctests run only for mutants that survive the rest.
set -euo pipefail

repo=$(cd "$(dirname "$0")/.." && pwd)
out=${MUTANTS_OUT:-$repo/target/mutants}
mkdir -p "$out"

cd "$repo"
if [ $# -eq 0 ]; then
    set -- -j 1 --timeout-multiplier 3
fi
scope=(--file 'core/src/sim/**' --file 'core/src/scenario/**')
for a in "$@"; do
    case "$a" in
        -f | --file | --file=*) scope=() ;;
    esac
done
exec cargo mutants --package intertrack-core "${scope[@]}" \
    --gitignore=true --output "$out" "$@"
