#!/usr/bin/env bash
# Builds the rfr staticlib for the Crazyflie's MCU, links it into a C test program with
# arm-none-eabi-gcc and the firmware's flags, runs it under QEMU (netduinoplus2 =
# STM32F405) and prints the memory figures of firmware/README.md ("Memory").
#
#   bash firmware/c-test/run.sh        # exit status 0 = every check passed
#
# Uses its own cargo target dir (RFR_CTEST_TARGET, default target/c-test under the
# workspace) because RUSTFLAGS differ from the host build's.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
tdir="${RFR_CTEST_TARGET:-$root/target/c-test}"
out="$tdir/c-test"
mkdir -p "$out"

app="$root/firmware/crazyflie-app"

# The app's build files, checked as far as possible without a firmware checkout:
# app-config is a Kconfig fragment with the options the app needs; the Makefile refuses
# to run without CRAZYFLIE_BASE; the Kbuild rule that builds and partially links the
# Rust archive is run here as the firmware's kbuild runs it (LD = arm-none-eabi-gcc,
# tools/kbuild/Makefile.kbuild), and its output is what the C program links.
if grep -Ev '^(#.*|CONFIG_[A-Z0-9_]+=(y|n|[0-9]+|"[^"]*"))?$' "$app/app-config"; then
    echo "app-config: lines above are not Kconfig assignments" >&2
    exit 1
fi
for opt in CONFIG_APP_ENABLE=y CONFIG_CONTROLLER_OOT=y CONFIG_ESTIMATOR_OOT=y; do
    grep -qx "$opt" "$app/app-config" || { echo "app-config: $opt missing" >&2; exit 1; }
done
if msg="$(make --no-print-directory -C "$app" CRAZYFLIE_BASE= 2>&1)" || [[ "$msg" != *"set CRAZYFLIE_BASE"* ]]; then
    echo "crazyflie-app/Makefile: expected a refusal without CRAZYFLIE_BASE, got: $msg" >&2
    exit 1
fi
mkdir -p "$out/app"
make --no-print-directory -f "$app/Kbuild" src="$app" obj="$out/app" \
    LD=arm-none-eabi-gcc RFR_TARGET_DIR="$tdir" "$out/app/rfr_rust.o"
obj="$out/app/rfr_rust.o"
echo "app files: app-config, Makefile and the Kbuild rule checked (rfr_rust.o built by it)"

# The Crazyflie firmware's compiler flags (tools/make/targets/cf2.mk and the main
# Makefile): Cortex-M4, Thumb, hard-float FPv4-SP, size-optimised, sections for gc.
CFLAGS=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -Os -g3 -std=gnu11
        -Wall -Wextra -Werror -ffunction-sections -fdata-sections -fno-common)
# The app's glue is compiled as is, against stand-in firmware headers (fw-mock/).
arm-none-eabi-gcc "${CFLAGS[@]}" -I"$root/firmware/include" -I"$here/fw-mock" \
    -nostartfiles -T "$here/link.ld" -Wl,--gc-sections -Wl,-Map="$out/c-test.map" -Wl,-z,noexecstack \
    "$here/startup.c" "$here/main.c" "$app/src/rfr_app.c" \
    "$obj" -lm -lc -lgcc \
    -o "$out/c-test.elf"

# Memory of the Rust archive in this link, from the map: input sections of rfr_rust.o
# (the archive linked whole; flash = .text/.rodata/.ARM.exidx, RAM = .data/.bss).
python3 - "$out/c-test.map" <<'PY'
import re, sys
flash = ram = 0
cur = None
for line in open(sys.argv[1]):
    if line.startswith("Discarded input sections"):
        skip = True
    if line.startswith("Memory map") or line.startswith("Linker script and memory map"):
        skip = False
    m = re.match(r"^ (\.\S+)\s*$", line)
    if m:
        cur = m.group(1)
        continue
    m = re.match(r"^ (\.\S+)?\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+)", line)
    if not m or globals().get("skip", True):
        continue
    sec = m.group(1) or cur
    size = int(m.group(3), 16)
    if not m.group(4).endswith("rfr_rust.o") or sec is None:
        continue
    cur = None
    if sec.startswith((".text", ".rodata", ".ARM.exidx", ".ARM.extab")):
        flash += size
    elif sec.startswith((".data", ".bss")):
        ram += size
print(f"libfirmware.a (as rfr_rust.o) linked: flash {flash} B ({flash/1024:.1f} KiB), static RAM {ram} B")
PY
arm-none-eabi-size "$out/c-test.elf"
arm-none-eabi-nm -C "$out/c-test.elf" >"$out/c-test.nm"
if grep -q "rust_begin_unwind\|core::panicking" "$out/c-test.nm"; then
    echo "panic machinery linked: yes — some ABI path can reach the panic handler" >&2
    exit 1
fi
echo "panic machinery linked: no"

# Static call-graph bounds of the glue's entry points (informational; the painted peaks
# below are the checked figures): with every callee, and without libm's large-argument
# reduction, which the ABI's input bounds keep unreachable (README, "Memory").
arm-none-eabi-objdump -d --no-show-raw-insn "$out/c-test.elf" >"$out/c-test.dis"
for w in "" "--without rem_pio2_large"; do
    # shellcheck disable=SC2086
    python3 "$here/stack_bound.py" "$out/c-test.dis" controllerOutOfTree estimatorOutOfTree \
        estimatorOutOfTreeInit $w | grep "static bound"
done

exec timeout "${RFR_QEMU_TIMEOUT:-120}" qemu-system-arm -M netduinoplus2 -nographic \
    -monitor none -serial none -semihosting-config enable=on,target=native \
    -kernel "$out/c-test.elf"
