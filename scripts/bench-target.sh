#!/usr/bin/env bash
# On-target benchmarks (issue 9): builds the benchmark firmware and the QEMU
# instruction-counting plugin, runs the firmware twice on QEMU's STM32F405
# (netduinoplus2) and checks that every component was counted and that both runs gave
# identical counts.
#
#   bash scripts/bench-target.sh [run dir]     # default: <firmware target dir>/bench-target
#
# Writes into the run dir: stdout.{1,2}, counts.{1,2}, bench.elf, objdump.txt, nm.txt,
# machine.txt — the inputs of scripts/bench_report.py (which bench-report.sh calls).
# RFR_BENCH_RUNS=1 runs once (no repeatability check); RFR_BENCH_OSQP=0 leaves out the
# OSQP C peer (needs .venv with osqp, see scripts/bench_osqp_c.py); RFR_FW_SNAPSHOT names
# the Crazyflie firmware snapshot the firmware-C peers are compiled from. Counts are printed,
# never compared with wall time.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
fw="$root/firmware/stm32f405"
cd "$fw"
tdir="$(cargo metadata --format-version 1 --no-deps | python3 -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')"
out="${1:-$tdir/bench-target}"
mkdir -p "$out"
out="$(cd "$out" && pwd)"

# The plugin: QEMU 7.2 loads it with -plugin; built against the API declared in the file.
cc -O2 -Wall -Wextra -shared -fPIC -o "$out/libinsncount.so" "$root/scripts/bench-target/insncount.c"

# The OSQP-generated C solver of the slalom QP (issue 9 §2), generated and cross-compiled
# now into the run dir (never committed); RFR_BENCH_OSQP=0 leaves it out.
features=()
linkargs=()
osqp_note="OSQP C: not built (RFR_BENCH_OSQP=0)"
if [ "${RFR_BENCH_OSQP:-1}" != 0 ]; then
    py="$root/.venv/bin/python"
    [ -x "$py" ] || { echo "bench-target: $py missing (scripts/test.sh sets up .venv; RFR_BENCH_OSQP=0 skips OSQP)" >&2; exit 1; }
    "$py" "$root/scripts/bench_osqp_c.py" "$out/osqp"
    features+=(osqp-c)
    linkargs+=(-C link-arg=-L"$out/osqp" -C link-arg=-lrfrosqp)
    osqp_note="OSQP C: $(cat "$out/osqp/osqp.txt")"
fi

# The Crazyflie firmware's own C as peers, compiled now from the firmware snapshot
# (RFR_FW_SNAPSHOT, default ../shared/vendor next to the repository) with the firmware's
# flags (firmware/stm32f405/cpeer/build.py; nothing of it is committed). Without the
# snapshot the peers are skipped with the reason in machine.txt, except in CI (CI set),
# where they are required.
snapshot="${RFR_FW_SNAPSHOT:-$root/../shared/vendor/crazyflie-firmware-2a18fc29.tar.xz}"
if [ -f "$snapshot" ]; then
    python3 "$fw/cpeer/build.py" "$snapshot" "$out/cpeer"
    features+=(firmware-c)
    linkargs+=(-C link-arg=-L"$out/cpeer" -C link-arg=-lrfrcpeer)
    cpeer_note="firmware C: $(cat "$out/cpeer/cpeer.txt")"
elif [ -n "${CI:-}" ]; then
    echo "bench-target: CI is set but the firmware snapshot $snapshot is missing (the firmware-C peers are required in CI; set RFR_FW_SNAPSHOT)" >&2
    exit 1
else
    cpeer_note="firmware C: not built (snapshot $snapshot not found; set RFR_FW_SNAPSHOT)"
    echo "bench-target: skipping the firmware-C peers: $snapshot not found" >&2
fi
if [ "${#features[@]}" -gt 0 ]; then
    cargo rustc --release --bin bench --features "${features[*]}" -- "${linkargs[@]}"
else
    cargo build --release --bin bench
fi
elf="$tdir/thumbv7em-none-eabihf/release/bench"
cp "$elf" "$out/bench.elf"
arm-none-eabi-objdump -d -C --no-show-raw-insn "$out/bench.elf" >"$out/objdump.txt"
arm-none-eabi-nm -S -C --size-sort "$out/bench.elf" >"$out/nm.txt"

addr() {
    local a
    a="$(arm-none-eabi-nm "$out/bench.elf" | awk -v s="$1" '$3 == s { print $1 }')"
    [ -n "$a" ] || { echo "bench-target: symbol $1 not found in the ELF" >&2; exit 1; }
    echo "0x$a"
}
begin="$(addr rfr_bench_begin)"
end="$(addr rfr_bench_end)"
flush="$(addr rfr_bench_flush)"

{
    echo "date (UTC): $(date -u '+%Y-%m-%d %H:%M')"
    echo "commit: $(git -C "$root" rev-parse --short HEAD)$(git -C "$root" diff --quiet HEAD -- linalg control estimators planning firmware benches/dense-mekf || echo ' (+ uncommitted changes)')"
    echo "host: $(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) CPUs; $(uname -sr)"
    echo "qemu: $(qemu-system-arm --version | head -1), machine netduinoplus2 (STM32F405, Cortex-M4F)"
    echo "rustc: $(rustc --version)"
    echo "binutils: $(arm-none-eabi-objdump --version | head -1)"
    echo "firmware: thumbv7em-none-eabihf, release (opt-level 3, fat LTO, 1 codegen unit, panic abort), -C target-cpu=cortex-m4"
    echo "$osqp_note"
    echo "$cpeer_note"
    echo "arm-none-eabi-gcc: $(arm-none-eabi-gcc --version | head -1)"
    arm-none-eabi-size "$out/bench.elf" | tail -1 | awk '{ printf "bench.elf: text %d B, data %d B, bss %d B\n", $1, $2, $3 }'
} >"$out/machine.txt"

runs="${RFR_BENCH_RUNS:-2}"
for k in $(seq 1 "$runs"); do
    rm -f "$out/counts.$k"
    t0=$(date +%s.%N)
    timeout "${RFR_QEMU_TIMEOUT:-300}" qemu-system-arm \
        -M netduinoplus2 -nographic -monitor none -serial none \
        -semihosting-config enable=on,target=native \
        -plugin "$out/libinsncount.so,begin=$begin,end=$end,flush=$flush,out=$out/counts.$k" \
        -kernel "$out/bench.elf" >"$out/stdout.$k"
    echo "bench-target: run $k: $(grep -c '^bench ' "$out/stdout.$k") components, $(grep -c '^r ' "$out/counts.$k") regions, $(awk -v t0="$t0" -v t1="$(date +%s.%N)" 'BEGIN { printf "%.1f", t1 - t0 }') s"
done
[ "$runs" -ge 2 ] || rm -f "$out/counts.2" "$out/stdout.2"
cat "$out/stdout.1"
python3 "$root/scripts/bench_report.py" check "$out"
echo "bench-target: run dir $out"
