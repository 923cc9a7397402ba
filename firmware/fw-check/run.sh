#!/usr/bin/env bash
# Builds the stock Crazyflie firmware and the same firmware with rfr's out-of-tree app
# (firmware/crazyflie-app) from a real firmware tree, then checks the linked cf2.elf
# against the stock one (fw_check.py: stack bounds per task, symbol hygiene, flash/RAM
# deltas, the rfr param/log tables). Exit status 0 = every check passed.
#
#   bash firmware/fw-check/run.sh                   # the vendored snapshot, or CRAZYFLIE_BASE
#   CRAZYFLIE_BASE=~/crazyflie-firmware bash firmware/fw-check/run.sh
#
# Firmware source, first found: $CRAZYFLIE_BASE (a user's checkout; read only — the
# stock build goes to KBUILD_OUTPUT in the build folder), else the snapshot
# ../shared/vendor/crazyflie-firmware-*.tar.xz beside the repository (unpacked into the
# build folder). Neither: a skip (exit 0) with the reason, or a failure when CI is set.
# Build folder: $RFR_FW_BUILD, default target/fw-check under the workspace (git-ignored);
# the app is built from a copy of crazyflie-app/ there, so the source tree stays clean.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${RFR_FW_BUILD:-$root/target/fw-check}"
mkdir -p "$build"
build="$(cd "$build" && pwd)"

if [ -n "${CRAZYFLIE_BASE:-}" ]; then
    [ -f "$CRAZYFLIE_BASE/tools/make/oot.mk" ] || {
        echo "fw-check: CRAZYFLIE_BASE=$CRAZYFLIE_BASE is not a crazyflie-firmware tree (no tools/make/oot.mk)" >&2
        exit 1
    }
    base="$(cd "$CRAZYFLIE_BASE" && pwd)"
    src_id="checkout $base"
else
    snap="$(ls "$root"/../shared/vendor/crazyflie-firmware-*.tar.xz 2>/dev/null | head -1 || true)"
    if [ -z "$snap" ]; then
        msg="no firmware: neither CRAZYFLIE_BASE nor ../shared/vendor/crazyflie-firmware-*.tar.xz beside the repository ($root/..)"
        if [ -n "${CI:-}" ]; then
            echo "fw-check: $msg; CI must provide shared/ beside the clone" >&2
            exit 1
        fi
        echo "fw-check: SKIPPED — $msg. Set CRAZYFLIE_BASE to a crazyflie-firmware checkout to run it."
        exit 0
    fi
    snap="$(cd "$(dirname "$snap")" && pwd)/$(basename "$snap")"
    name="$(basename "$snap" .tar.xz)"
    base="$build/$name/crazyflie-firmware"
    if [ ! -f "$build/$name/.unpacked" ]; then
        rm -rf "${build:?}/$name"
        mkdir -p "$build/$name"
        tar -xJf "$snap" -C "$build/$name"
        touch "$build/$name/.unpacked"
    fi
    src_id="snapshot $(basename "$snap")"
fi
echo "fw-check: firmware from the $src_id; build folder $build"

# Untracked files under firmware/ before the builds (compared at the end: the builds must
# not leave outputs in the source tree).
untracked() { git -C "$root" status --porcelain --untracked-files=all -- firmware 2>/dev/null | grep "^??" || true; }
untracked_before="$(untracked)"

jobs="${RFR_FW_JOBS:-2}"
# The stock image, built out of tree (the firmware's kbuild honours KBUILD_OUTPUT).
# Same path length as the app's output ($build/app/build): __FILE__ strings of the
# firmware's asserts embed the output path, so the flash delta compares like with like.
stock="$build/stk/build"
if [ ! -f "$stock/cf2.elf" ] || [ "$(cat "$stock/.base" 2>/dev/null)" != "$base" ]; then
    rm -rf "$stock"
    mkdir -p "$stock"
    make --no-print-directory -C "$base" KBUILD_OUTPUT="$stock" cf2_defconfig >"$stock/build.log" 2>&1
    make --no-print-directory -C "$base" KBUILD_OUTPUT="$stock" -j"$jobs" >>"$stock/build.log" 2>&1 || {
        tail -30 "$stock/build.log" >&2
        echo "fw-check: the stock firmware did not build (log: $stock/build.log)" >&2
        exit 1
    }
    echo "$base" >"$stock/.base"
fi
echo "fw-check: stock image $stock/cf2.elf"

# The app, from a fresh copy of crazyflie-app/ (its kbuild writes objects beside the
# sources); cargo's target dir is kept between runs.
app="$build/app"
rm -rf "$app"
mkdir -p "$app"
cp -r "$root/firmware/crazyflie-app/." "$app/"
rm -rf "$app/build" "$app/rust-target"
make --no-print-directory -C "$app" CRAZYFLIE_BASE="$base" RFR_CRATE="$root/firmware" \
    RFR_TARGET_DIR="$build/rust-target" -j"$jobs" >"$build/app.log" 2>&1 || {
    tail -40 "$build/app.log" >&2
    echo "fw-check: the app did not build against the firmware (log: $build/app.log)" >&2
    exit 1
}
echo "fw-check: app image $app/build/cf2.elf (every _Static_assert of rfr_app.c held against the real headers)"

rc=0
python3 "$here/fw_check.py" --stock "$stock" --app "$app" --base "$base" --build-log "$build/app.log" \
    --report "$build/report.md" || rc=$?
if [ "$(untracked)" != "$untracked_before" ]; then
    echo "fw-check: FAIL  the builds changed the source tree under firmware/:" >&2
    diff <(echo "$untracked_before") <(untracked) >&2 || true
    rc=1
else
    echo "fw-check: source tree under firmware/ unchanged by the builds"
fi
exit "$rc"
