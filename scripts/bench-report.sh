#!/usr/bin/env bash
# Regenerates BENCHMARKS.md from measurements:
#
#   bash scripts/bench-report.sh                # target benchmarks + every host criterion bench
#   bash scripts/bench-report.sh --target-only  # target section only (about a minute)
#   QUICK=1 bash scripts/bench-report.sh        # shorter criterion measurement (noisier)
#
# Target: scripts/bench-target.sh (benchmark firmware on QEMU with the instruction-counting
# plugin, run twice) → scripts/bench_report.py writes the section between the
# `bench-target` markers. Host: `cargo bench -p benches` (all criterion benchmarks with
# their peers) → the `bench-host-all` section (every estimates.json). The per-crate host
# sections (hand-written readings of earlier runs) are kept as they are; the linalg table
# in them is rewritten by its own scripts/bench-host.sh.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
target_only=0
for a in "$@"; do
    case "$a" in
        --target-only) target_only=1 ;;
        *) echo "bench-report.sh: unknown argument $a (use --target-only)" >&2; exit 2 ;;
    esac
done
run="$(mktemp -d "${TMPDIR:-/tmp}/rfr-bench-target.XXXXXX")"
trap 'rm -rf "$run"' EXIT
bash scripts/bench-target.sh "$run"
if [ "$target_only" = 1 ]; then
    python3 scripts/bench_report.py write "$run" BENCHMARKS.md
    exit 0
fi
args=()
if [[ "${QUICK:-0}" == 1 ]]; then
    args=(--warm-up-time 1 --measurement-time 2)
fi
lscpu | grep -E '^(Model name|CPU\(s\)|Thread|Core)' || true
uptime
load0="$(cut -d' ' -f1 /proc/loadavg)"
cargo bench -p benches --bench '*' -- "${args[@]}"
# The load is part of the result on a shared machine: the report states it.
export RFR_BENCH_LOAD="$(nproc) CPUs, load average $load0 when the run started and $(cut -d' ' -f1 /proc/loadavg) when it ended"
crit="${CARGO_TARGET_DIR:-$root/target}/criterion"
python3 scripts/bench_report.py write "$run" BENCHMARKS.md --criterion "$crit"
