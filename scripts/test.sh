#!/usr/bin/env bash
# rfr's whole test suite — the one command CI runs (.ci/run) and README shows.
#
#   bash scripts/test.sh            # everything
#   bash scripts/test.sh qemu asm   # setup, then only the named steps (ids below)
#
# Works on a fresh Debian machine that has only rustup and Python 3 (run as root, or with
# sudo available): it first installs what is missing — Debian packages (QEMU, the Arm GNU
# toolchain for objdump, a host C linker, python3-venv, cmake), the thumbv7em-none-eabihf
# target, rustfmt and clippy, the pinned codegen venv in .venv and the pinned mdbook in
# .tools (the course book's builder) — skipping each part
# that is already in place, so repeated runs go straight to the checks. Then it runs every
# check below and stops at the first failure with the step's name.
#
# RFR_DATA (the real Crazyflie logs, see README): if unset, real-data tests print a skip
# reason (and fail when CI is set: testkit's policy); .ci/run sets it. Environment knobs: CARGO_TARGET_DIR is honoured; RFR_SKIP_SETUP=1
# skips the installation part (for machines that are known to be ready).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

if ! command -v cargo >/dev/null 2>&1 && [ -f "$HOME/.cargo/env" ]; then
    # shellcheck disable=SC1091
    . "$HOME/.cargo/env"
fi
command -v cargo >/dev/null 2>&1 || { echo "test.sh: cargo not found — install rustup (https://rustup.rs)" >&2; exit 1; }
command -v rustup >/dev/null 2>&1 || { echo "test.sh: rustup not found — install rustup (https://rustup.rs); a distribution's cargo cannot add the thumbv7em target" >&2; exit 1; }
command -v python3 >/dev/null 2>&1 || { echo "test.sh: python3 not found — install Python 3.11+ (Debian: apt-get install python3)" >&2; exit 1; }

EMBEDDED_TARGET=thumbv7em-none-eabihf
APT_PACKAGES=(qemu-system-arm gcc-arm-none-eabi libnewlib-arm-none-eabi binutils-arm-none-eabi cmake make xz-utils chromium fonts-dejavu-core)
VENV="$root/.venv"
FW="$root/firmware/stm32f405"

# ------------------------------------------------------------------------- step runner
STEP_NAMES=()
STEP_TIMES=()
STEP_STATUS=()
STEP_CPU=()
T0=$(date +%s)

# CPU seconds (user + sys) used so far by finished child processes: with the wall time it
# shows how much of a step was waiting for cores shared with other work.
# (`times` must run in this shell, not in a $(...) subshell, whose counters start at 0.)
TIMES_FILE="$(mktemp)"
trap 'rm -f "$TIMES_FILE"' EXIT
CPU_NOW=0
child_cpu() {
    times >"$TIMES_FILE"
    CPU_NOW=$(tail -1 "$TIMES_FILE" | awk '{ t = 0; for (i = 1; i <= 2; i++) { split($i, a, "m"); t += a[1] * 60 + a[2] }; printf "%d", t }')
}

summary() {
    echo
    echo "==================== summary ===================="
    local i
    printf '  %-4s %-38s %6s %8s\n' "" "step" "wall" "cpu"
    for i in "${!STEP_NAMES[@]}"; do
        printf '  %-4s %-38s %5ss %7ss\n' "${STEP_STATUS[$i]}" "${STEP_NAMES[$i]}" "${STEP_TIMES[$i]}" "${STEP_CPU[$i]}"
    done
    child_cpu
    printf '  %-43s %5ss %7ss   (load average now: %s)\n' "total" "$(($(date +%s) - T0))" \
        "$CPU_NOW" "$(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo '?')"
}

ONLY=("$@")
step() { # step <id> <name> <function>
    local id="$1" name="$2" fn="$3" t rc c
    if [ "${#ONLY[@]}" -gt 0 ] && [[ " ${ONLY[*]} " != *" $id "* ]]; then
        return 0
    fi
    echo
    echo "==================== $name ===================="
    t=$(date +%s)
    child_cpu
    c=$CPU_NOW
    set +e
    ( set -euo pipefail; "$fn" )
    rc=$?
    set -e
    STEP_NAMES+=("$name")
    STEP_TIMES+=("$(($(date +%s) - t))")
    child_cpu
    STEP_CPU+=("$((CPU_NOW - c))")
    if [ "$rc" -ne 0 ]; then
        STEP_STATUS+=("FAIL")
        echo "---- $name: FAILED (exit $rc) after ${STEP_TIMES[-1]} s (cpu ${STEP_CPU[-1]} s)"
        summary
        echo
        echo "test.sh: FAILED at step '$name'" >&2
        exit 1
    fi
    STEP_STATUS+=("ok")
    echo "---- $name: ok (${STEP_TIMES[-1]} s, cpu ${STEP_CPU[-1]} s)"
}

as_root() {
    if [ "$(id -u)" -eq 0 ]; then
        "$@"
    elif command -v sudo >/dev/null 2>&1; then
        sudo "$@"
    else
        echo "test.sh: need root to run: $*" >&2
        return 1
    fi
}

# ------------------------------------------------------------------------------- setup
setup_debian_packages() {
    local missing=() p
    for p in "${APT_PACKAGES[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
    done
    # Host C linker for Rust binaries, and the venv module (both absent on minimal Debian).
    command -v cc >/dev/null 2>&1 || missing+=(gcc libc6-dev)
    python3 -c 'import ensurepip, venv' >/dev/null 2>&1 || missing+=(python3-venv)
    if [ "${#missing[@]}" -eq 0 ]; then
        echo "all Debian packages present: ${APT_PACKAGES[*]}"
        return 0
    fi
    command -v apt-get >/dev/null 2>&1 || { echo "missing ${missing[*]} and no apt-get: install them by hand" >&2; return 1; }
    echo "installing: ${missing[*]}"
    as_root env DEBIAN_FRONTEND=noninteractive apt-get update
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${missing[@]}"
}

setup_rust() {
    # The toolchain pinned in rust-toolchain.toml, with its target and components
    # (rustup >= 1.28 installs it on `toolchain install`; older rustups on first use).
    rustup toolchain install 2>/dev/null || rustup show >/dev/null
    if rustup target list --installed | grep -qx "$EMBEDDED_TARGET"; then
        echo "rustup target $EMBEDDED_TARGET present"
    else
        rustup target add "$EMBEDDED_TARGET"
    fi
    local c
    for c in rustfmt clippy; do
        if rustup component list --installed | grep -q "^$c"; then
            echo "rustup component $c present"
        else
            rustup component add "$c"
        fi
    done
    cargo --version
    rustc --version
}

setup_python() {
    local stamp="$VENV/.requirements.sha256" want
    want="$(sha256sum codegen/requirements.txt | cut -d' ' -f1)"
    if [ -x "$VENV/bin/python" ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
        echo ".venv matches codegen/requirements.txt ($want)"
        return 0
    fi
    [ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r codegen/requirements.txt
    echo "$want" >"$stamp"
    "$VENV/bin/python" -m pip freeze --quiet | sed 's/^/  /'
}

setup_mdbook() {
    # The course book's builder, pinned in scripts/book.sh, into the project's .tools/.
    bash scripts/book.sh --install
}

check_prerequisites() {
    # After setup: every tool a later step runs, each missing one named on one line with
    # what provides it (setup installs them on Debian; elsewhere install them by hand).
    local missing=0 t pkg
    for t in cc:gcc qemu-system-arm:qemu-system-arm arm-none-eabi-gcc:gcc-arm-none-eabi \
        arm-none-eabi-objdump:binutils-arm-none-eabi arm-none-eabi-readelf:binutils-arm-none-eabi \
        cmake:cmake make:make; do
        pkg="${t#*:}"
        t="${t%%:*}"
        command -v "$t" >/dev/null 2>&1 || { echo "test.sh: missing $t — install the Debian package $pkg" >&2; missing=1; }
    done
    command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 ||
        { echo "test.sh: missing chromium — install the Debian package chromium (the browser tests need it)" >&2; missing=1; }
    [ -x "$VENV/bin/python" ] || { echo "test.sh: missing $VENV — run without RFR_SKIP_SETUP=1 (needs python3-venv)" >&2; missing=1; }
    rustup target list --installed | grep -qx "$EMBEDDED_TARGET" ||
        { echo "test.sh: missing rustup target $EMBEDDED_TARGET — rustup target add $EMBEDDED_TARGET" >&2; missing=1; }
    [ "$missing" -eq 0 ] && echo "all prerequisites present"
    return "$missing"
}

report_data() {
    if [ -z "${RFR_DATA:-}" ]; then
        echo "RFR_DATA is unset: real-data tests will be skipped (they print why; with CI set they fail)."
        echo "Set RFR_DATA=<path to shared/data> to run them (CI does, via .ci/run)."
    else
        local d="$RFR_DATA"
        case "$d" in /*) ;; *) d="$root/$d" ;; esac
        if [ ! -d "$d" ]; then
            echo "RFR_DATA=$RFR_DATA is set but $d is not a directory" >&2
            return 1
        fi
        echo "RFR_DATA=$RFR_DATA: real-data tests run"
    fi
}

# ------------------------------------------------------------------------------ checks
check_fmt() {
    cargo fmt --all -- --check
    (cd "$FW" && cargo fmt -- --check)
}

check_clippy() {
    cargo clippy --workspace --all-targets -- -D warnings
}

check_docs() { RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps; }

check_book() {
    # The course book (book/): pages, figures made by rfr's commands (the real-log ones
    # with RFR_DATA), includes by anchor, links, and the exercise checks against the
    # reference solutions (pass) and the empty stubs (fail).
    bash scripts/book.sh
}

check_tests() {
    # `benches` holds only criterion benchmarks (no tests); clippy --all-targets above
    # already proves they compile, so its heavy peers (faer, clarabel, criterion) are not
    # built a second time here. The exercises' checks fail against their stubs by design;
    # the book step runs them both ways.
    cargo test --workspace --exclude benches --exclude rfr-exercises
}

check_codegen() {
    # Committed generated code current (fixtures within their tolerance, no orphan files),
    # and byte-identical under several numerical back-ends (OpenBLAS core types, numpy's
    # SIMD dispatch off): the stand-in for another CPU.
    (cd codegen && ../.venv/bin/python -m rfr_codegen --check --backends)
}

check_drift() {
    # The drift checks the codegen step leaves to cargo: the firmware header, the
    # figure-8 recording, the runner's golden file, the estimators' golden CSVs, orphan
    # files. `bash scripts/check-drift.sh` alone runs all of them and codegen's;
    # `RFR_BLESS=1 bash scripts/check-drift.sh` refreshes every artefact.
    bash scripts/check-drift.sh header recording golden estimators orphans
}

check_no_std() {
    # The embedded crates (no_std, no alloc) must build for the Crazyflie's Cortex-M4F.
    cargo build --target "$EMBEDDED_TARGET" -p linalg -p control -p estimators -p planning -p firmware
    cargo build --target "$EMBEDDED_TARGET" -p sim --no-default-features
}

check_target_asm() {
    bash scripts/check-target-asm.sh
}

host_triple() { rustc -vV | sed -n 's/^host: //p'; }

check_on_target_host_side() {
    # The runner crate is its own workspace: lint it for the target and, on the host,
    # check that its golden vectors are the host's current f32 results.
    local host
    host="$(host_triple)"
    (cd "$FW" && cargo clippy --release --lib --bins -- -D warnings)
    (cd "$FW" && cargo clippy --lib --tests --target "$host" -- -D warnings)
    (cd "$FW" && cargo test --lib --target "$host")
}

check_c_abi() {
    # The staticlib linked into a C program with the Crazyflie firmware's flags, run under QEMU.
    bash firmware/c-test/run.sh
}

check_fw_real() {
    # The stock Crazyflie firmware and the firmware with rfr's app, built from the real
    # firmware (../shared/vendor snapshot, or CRAZYFLIE_BASE), and the linked cf2.elf
    # checked against the stock one: stack per task, symbols, flash/RAM, param/log
    # tables (firmware/fw-check). Skips with a reason when there is no firmware, unless
    # CI is set.
    bash firmware/fw-check/run.sh
}

check_qemu() {
    # Runs every on-target case on the emulated STM32F405; the exit status comes from
    # semihosting (0 only if the closing line says 0 failed).
    local log rc=0
    log="$(mktemp)"
    (cd "$FW" && cargo run --release --bin target-tests) 2>&1 | tee "$log" || rc=$?
    # Belt and braces: the closing line must be there and report no failure.
    if [ "$rc" -eq 0 ] && ! grep -Eq '^[0-9]+ passed, 0 failed$' "$log"; then
        echo "no '<N> passed, 0 failed' line in the QEMU output" >&2
        rc=1
    fi
    rm -f "$log"
    [ "$rc" -eq 0 ] || return "$rc"
    # Software-in-the-loop: the SIL image flies a 4 s figure-8 and the gates (MEKF on flow
    # + ToF) in closed loop with the host simulator, instructions counted per tick by the
    # bench-target plugin (needs cc), and must equal the host ABI flight bit for bit with
    # counts of the benchmark tick's size; bad guests (stand-ins at init, the real image
    # asked to panic, hang or send garbage at tick 57) must end the flight with one line
    # naming the tick. These fly the default image (the flight code as flashed: its
    # per-tick counts are the app's). Then the image with the on-board planner (feature
    # replan): the gates flight with a moved gate, re-planned on the target, must equal the
    # host ABI's and pass the moved gate (replan_flight).
    local sil_default
    sil_default="$(mktemp)"
    (cd "$FW" && cargo build --release --bin sil)
    cp "$FW/target/thumbv7em-none-eabihf/release/sil" "$sil_default"
    RFR_SIL_IMAGE="$sil_default" \
        cargo test -p mission --test sil_flight -- --include-ignored --nocapture || rc=$?
    rm -f "$sil_default"
    [ "$rc" -eq 0 ] || return "$rc"
    (cd "$FW" && cargo build --release --bin sil --features replan)
    RFR_SIL_IMAGE="$FW/target/thumbv7em-none-eabihf/release/sil" \
        cargo test -p mission --test replan_flight -- --include-ignored --nocapture
}

check_bench_target() {
    # The on-target benchmark harness (issue 9): builds the benchmark firmware, runs it
    # twice on QEMU with the instruction-counting plugin, and fails unless every
    # component was counted, both runs gave identical counts and every instruction-count
    # goal in scripts/bench_report.py's GATED list is still met (a regression fails);
    # counts are never compared with wall time. The firmware-C peers need the firmware
    # snapshot (RFR_FW_SNAPSHOT); with CI set it is required.
    RFR_BENCH_RUNS=2 bash scripts/bench-target.sh
}

check_fuzz() {
    # The cargo-fuzz workspace (fuzz/, RELIABILITY.md): formatting, then every committed
    # fuzz input (fuzz/corpus, fuzz/regressions) replayed through the same harness on
    # stable — no nightly or cargo-fuzz needed. RFR_FUZZ_SMOKE=1 adds a 10 s libFuzzer run
    # per target (needs `cargo +nightly fuzz`; its release build with sanitizer
    # instrumentation takes minutes, hence not by default).
    # The root workspace's target dir: dependencies built by the steps above are reused
    # where their features and profile match.
    export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"
    (cd fuzz && cargo fmt --all -- --check)
    (cd fuzz && cargo test -p rfr-fuzz-harness --features cli)
    if [ "${RFR_FUZZ_SMOKE:-0}" = 1 ]; then
        local t
        for t in flightlog_parse trajectory_csv params_toml plan_toml firmware_measurements; do
            cargo +nightly fuzz run "$t" "$(mktemp -d)" "fuzz/corpus/$t" --features cli -- \
                -max_total_time=10 -max_len=4096 -rss_limit_mb=2048
        done
    fi
}

# -------------------------------------------------------------------------------- main
STEP_IDS="fmt codegen clippy docs book test drift nostd asm target-host qemu bench-target c-abi fw-real fuzz"
for a in "${ONLY[@]}"; do
    [[ " $STEP_IDS " == *" $a "* ]] || { echo "test.sh: unknown step '$a' (steps: $STEP_IDS)" >&2; exit 2; }
done
# Setup and the RFR_DATA report always run (setup is quick when everything is in place).
ONLY_SAVED=("${ONLY[@]}")
ONLY=()
if [ "${RFR_SKIP_SETUP:-0}" != 1 ]; then
    step setup "setup: Debian packages" setup_debian_packages
    step setup "setup: Rust toolchain" setup_rust
    step setup "setup: Python venv" setup_python
    step setup "setup: mdbook (pinned, .tools/)" setup_mdbook
fi
step data "prerequisites" check_prerequisites
step data "RFR_DATA" report_data
ONLY=("${ONLY_SAVED[@]}")
# Cheap checks first (seconds), so a stale file or a formatting slip fails before the
# long compiles.
step fmt "cargo fmt --check" check_fmt
step codegen "codegen --check (+ back-ends)" check_codegen
step clippy "cargo clippy -D warnings" check_clippy
step docs "cargo doc -D warnings" check_docs
step book "course book (mdbook, figures, links, exercises)" check_book
step test "cargo test --workspace (not benches, exercises)" check_tests
step drift "generated artefacts current (goldens, recording, header, orphans)" check_drift
step nostd "no_std build ($EMBEDDED_TARGET)" check_no_std
step asm "target asm (vsqrt/vfma)" check_target_asm
step target-host "on-target runner: host side" check_on_target_host_side
step qemu "QEMU on-target tests" check_qemu
step bench-target "on-target benchmark harness (QEMU)" check_bench_target
step c-abi "C program linking the firmware staticlib (QEMU)" check_c_abi
step fw-real "real Crazyflie firmware: build + cf2.elf checks" check_fw_real
step fuzz "fuzz corpus replay (fuzz/)" check_fuzz
summary
echo
if [ "${#ONLY[@]}" -gt 0 ]; then
    echo "test.sh: selected checks passed (${ONLY[*]}); the full suite is: bash scripts/test.sh"
else
    echo "test.sh: all checks passed"
fi
