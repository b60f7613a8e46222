#!/usr/bin/env bash
# Mutation testing of src/sim/ and src/scenario/ with cargo-mutants
# (`cargo install cargo-mutants`). Not part of CI or `cargo test`.
#
# Rebuilding the whole crate (wgpu, egui, the renderer, 20 test binaries) per
# mutant takes minutes, so this builds a small *harness crate*, also named
# `intertrack`, holding copies of src/sim and src/scenario, the assets and fuzz
# corpus they read, and the integration tests that use only those two modules:
#   accuracy.rs, closed_form.rs, properties.rs, fuzz_corpus.rs,
#   digital_metrics.rs, solver_stats.rs, disturbance_rate.rs, event_location.rs,
#   limits.rs,
#   and robot.rs
#   without its two tests that run the binary or the app
#   (cli_rejects_a_bad_limit_with_exit_2_and_writes_nothing,
#   the_app_lists_and_runs_the_presets).
# Left out: the tests of the CLI, atlas, Monte Carlo, renderer and app, and
# reference_selftest.rs (it tests only the test-side reference integrator).
# The harness runs a subset of the real suite, so its caught share is a lower
# bound for the real suite's.
#
# Usage: scripts/mutants.sh [cargo-mutants arguments...]
#   e.g. scripts/mutants.sh --list
#        scripts/mutants.sh -j 1 --timeout-multiplier 3 -f src/sim/theorem.rs
#        scripts/mutants.sh -j 1 --timeout-multiplier 3 --shard 0/3 --sharding round-robin
#   then scripts/mutants_table.py target/mutants-harness/mutants.out/outcomes.json
# Arguments replace the defaults (-j 1 --timeout-multiplier 3).
# Environment: MUTANTS_HARNESS (default target/mutants-harness) is where the
# harness crate is built; its target/ is kept between runs. Results go to
# MUTANTS_HARNESS/mutants.out/ (outcomes.json, caught.txt, missed.txt, ...).
# Without arguments it runs every mutant, one build at a time, with a
# timeout of 3x the baseline test time. `cargo test` runs the unit tests,
# the integration tests and then the doctests, each only if the ones before
# passed, so the doctests (slow to build) run only for mutants that survive
# the rest.
set -euo pipefail

repo=$(cd "$(dirname "$0")/.." && pwd)
h=${MUTANTS_HARNESS:-$repo/target/mutants-harness}
mkdir -p "$h"
h=$(cd "$h" && pwd)

# Fresh copies of everything but target/ (kept for incremental builds).
rm -rf "$h/src" "$h/tests" "$h/assets" "$h/fuzz"
mkdir -p "$h/src" "$h/tests/common" "$h/assets" "$h/fuzz/src"
cp -r "$repo/src/sim" "$repo/src/scenario" "$h/src/"
cp -r "$repo/assets/scenarios" "$h/assets/"
cp "$repo/fuzz/src/inputs.rs" "$h/fuzz/src/"
cp -r "$repo/fuzz/corpus" "$h/fuzz/"
cp "$repo/Cargo.lock" "$h/"
for t in accuracy closed_form properties fuzz_corpus digital_metrics solver_stats disturbance_rate event_location limits; do
    cp "$repo/tests/$t.rs" "$h/tests/"
done
cp "$repo/tests/common/reference.rs" "$h/tests/common/"

# robot.rs without the tests that need the binary or crate::ui.
awk '
    /^use std::process::Command;$/ { next }
    skip { if ($0 == "}") skip = 0; next }
    /^#\[test\]$/ { held = $0; next }
    held != "" {
        if ($0 ~ /^fn (cli_rejects_a_bad_limit_with_exit_2_and_writes_nothing|the_app_lists_and_runs_the_presets)\(/) {
            skip = 1; held = ""; next
        }
        print held; held = ""
    }
    { print }
' "$repo/tests/robot.rs" > "$h/tests/robot.rs"
if grep -q 'CARGO_BIN_EXE\|intertrack::ui' "$h/tests/robot.rs"; then
    echo "mutants.sh: could not trim tests/robot.rs (its CLI or app tests changed)" >&2
    exit 1
fi

# One test binary instead of five: a mutant relinks one, not five.
{
    echo "//! The harness's integration tests, one binary (built by scripts/mutants.sh)."
    echo "// (Two of the files load tests/common as their own module.)"
    echo "#![allow(clippy::duplicate_mod)]"
    for t in accuracy closed_form properties fuzz_corpus robot digital_metrics solver_stats disturbance_rate event_location limits; do
        printf '\n#[path = "%s.rs"]\nmod %s;\n' "$t" "$t"
    done
} > "$h/tests/harness.rs"

cat > "$h/tests/common/mod.rs" <<'RS'
//! Shared test helpers (the harness has no binary: no `cli` helpers).
#![allow(dead_code)]

pub mod reference;
RS

cat > "$h/src/lib.rs" <<'RS'
//! Mutation-testing harness: intertrack's simulation core and scenarios only
//! (built by scripts/mutants.sh).

pub mod scenario;
pub mod sim;
RS

# The dependencies of src/sim and src/scenario, at the repository's versions
# (Cargo.lock is copied too), and its lean debug profile.
dep() { grep -E "^$1 = " "$repo/Cargo.toml"; }
cat > "$h/Cargo.toml" <<TOML
[package]
name = "intertrack"
version = "0.1.0"
edition = "2021"
publish = false
autotests = false

[[test]]
name = "harness"
path = "tests/harness.rs"

[dependencies]
$(dep glam)
$(dep serde)
$(dep thiserror)
$(dep toml)

[profile.dev]
debug = "line-tables-only"

[profile.dev.package."*"]
opt-level = 2
debug = false

# Not a member of any workspace above it.
[workspace]
TOML

cd "$h"
if [ $# -eq 0 ]; then
    set -- -j 1 --timeout-multiplier 3
fi
# The scratch copy starts from the harness's built dependencies.
exec cargo mutants --copy-target=true "$@"
