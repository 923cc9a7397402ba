#!/usr/bin/env python3
"""Checks of the Crazyflie image with rfr's app (cf2.elf, cf2.map) against the stock
image built from the same firmware tree. Each check prints its figures and PASS/FAIL;
the exit status is 1 when any fails. Run by run.sh (which builds both images).

1. Stack: the static bound of every app entry point (c-test/stack_bound.py on the
   disassembly, through the firmware functions it calls; the firmware's assertFail,
   which resets the MCU, is a leaf) plus the frames of the firmware functions above it
   on the task that calls it (chains below, each link checked in the disassembly) plus
   the FreeRTOS context-switch reserve must fit the task's stack.
2. Symbols: the app's objects export only the firmware's out-of-tree entry points,
   appMain and rfr_*; every symbol the stock image takes from newlib/libgcc (memcpy,
   sinf, __aeabi_dmul, …) is taken from the same archive member with the app (link
   maps); compiler_builtins' libm copy is not linked.
3. Memory: flash (every loaded section) and RAM (every allocated section in SRAM and
   CCM: data, bss, task stacks) of the app image minus the stock image.
4. Tables: the firmware's param and log tables (between _param_start/_param_stop and
   _log_start/_log_stop) hold group `rfr` with exactly the names rfr_app.c declares,
   pointing into rfr_params / rfr_log.
"""
import argparse
import os
import re
import struct
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "c-test"))
import stack_bound  # noqa: E402

# Task stacks (src/config/config.h, FreeRTOSConfig.h of the firmware:
# configMINIMAL_STACK_SIZE = 150 words). Read from the tree by `task_stacks` when present.
MIN_STACK_WORDS = 150
# FreeRTOS ARM_CM4F port: a context switch saves on the task's stack the exception
# frame with the lazily stacked FPU registers (26 words) and r4-r11, r14 plus s16-s31
# (PendSV: 10 + 16 words): 52 words that must stay free at any point of a task.
CONTEXT_RESERVE = 52 * 4
# Flash and RAM budgets of the app over the stock image (issue 8 / 16).
FLASH_BUDGET = 64 * 1024
RAM_BUDGET = 8 * 1024
# Entry points: (entry, task, chain of firmware callers on that task, what it is).
ENTRIES = [
    ("estimatorOutOfTreeInit", "system",
     ["systemTask", "stabilizerInit", "stateEstimatorInit", "stateEstimatorSwitchTo"],
     "first estimator init (boot)"),
    ("controllerOutOfTreeInit", "system", ["systemTask", "stabilizerInit", "controllerInit"],
     "first controller init (boot)"),
    ("estimatorOutOfTreeTest", "system", ["systemTask", "stabilizerTest", "stateEstimatorTest"],
     "self test (boot)"),
    ("controllerOutOfTreeTest", "system", ["systemTask", "stabilizerTest", "controllerTest"],
     "self test (boot)"),
    ("estimatorOutOfTree", "stabilizer", ["stabilizerTask", "stateEstimator"],
     "estimator update, 1 kHz (incl. est_reset and supervisor re-inits)"),
    ("controllerOutOfTree", "stabilizer", ["stabilizerTask", "controller"], "controller, 1 kHz"),
    ("estimatorOutOfTreeInit", "stabilizer", ["stabilizerTask", "stateEstimatorSwitchTo"],
     "estimator init after a switch"),
    ("controllerOutOfTreeInit", "stabilizer", ["stabilizerTask", "controllerInit"],
     "controller init after a switch"),
]
STOP = ["assertFail"]
# Symbols the firmware's own C code must keep taking from newlib/libgcc (issue 16).
LIBC_SYMBOLS = ["memcpy", "memset", "sinf", "cosf", "atan2f", "powf", "__aeabi_dmul",
                "__aeabi_dadd", "__aeabi_ddiv", "__aeabi_d2f", "__aeabi_f2d"]
OOT_EXPORTS = {"controllerOutOfTreeInit", "controllerOutOfTreeTest", "controllerOutOfTree",
               "estimatorOutOfTreeInit", "estimatorOutOfTreeTest", "estimatorOutOfTree",
               "appMain"}
LIB_ARCHIVES = ("libc.a", "libc_nano.a", "libm.a", "libgcc.a", "libg.a", "libg_nano.a")

failures = []


def check(ok, what):
    print(f"  {'PASS' if ok else 'FAIL'}  {what}")
    if not ok:
        failures.append(what)


# ------------------------------------------------------------------------------ ELF
class Elf:
    """A minimal little-endian ELF32 reader: sections and the symbol table."""

    def __init__(self, path):
        self.data = open(path, "rb").read()
        d = self.data
        if d[:4] != b"\x7fELF" or d[4] != 1 or d[5] != 1:
            raise ValueError(f"{path}: not a little-endian ELF32 file")
        shoff, = struct.unpack_from("<I", d, 0x20)
        shentsize, shnum, shstrndx = struct.unpack_from("<HHH", d, 0x2E)
        raw = [struct.unpack_from("<IIIIIIIIII", d, shoff + i * shentsize) for i in range(shnum)]
        names = raw[shstrndx]
        self.sections = []
        for (name, typ, flags, addr, off, size, link, info, align, entsize) in raw:
            self.sections.append(dict(name=self._str(names[4], name), type=typ, flags=flags,
                                      addr=addr, off=off, size=size, link=link, entsize=entsize))
        self.symbols = []
        for s in self.sections:
            if s["type"] == 2:  # SHT_SYMTAB
                strtab = self.sections[s["link"]]["off"]
                for i in range(s["size"] // 16):
                    name, value, size, info, other, shndx = struct.unpack_from(
                        "<IIIBBH", d, s["off"] + 16 * i)
                    self.symbols.append(dict(name=self._str(strtab, name), value=value,
                                             size=size, bind=info >> 4, type=info & 15,
                                             shndx=shndx))

    def _str(self, base, off):
        end = self.data.index(b"\0", base + off)
        return self.data[base + off:end].decode("latin-1")

    def symbol(self, name):
        for s in self.symbols:
            if s["name"] == name:
                return s
        raise KeyError(name)

    def read(self, addr, n):
        for s in self.sections:
            if s["flags"] & 2 and s["type"] != 8 and s["addr"] <= addr and addr + n <= s["addr"] + s["size"]:
                o = s["off"] + addr - s["addr"]
                return self.data[o:o + n]
        raise KeyError(f"address {addr:#x} not in a loaded section")

    def cstr(self, addr):
        out = b""
        while True:
            c = self.read(addr + len(out), 1)
            if c == b"\0":
                return out.decode("latin-1")
            out += c

    def memory(self):
        """(flash, sram, ccm) bytes: loaded sections (flash image, incl. the initial
        values of .data) and allocated sections by region (SRAM 0x2000_0000, CCM
        0x1000_0000)."""
        flash = sram = ccm = 0
        for s in self.sections:
            if not s["flags"] & 2 or s["size"] == 0:  # SHF_ALLOC
                continue
            if s["type"] != 8:  # not NOBITS: in the image
                flash += s["size"]
            if 0x20000000 <= s["addr"] < 0x20020000:
                sram += s["size"]
            elif 0x10000000 <= s["addr"] < 0x10010000:
                ccm += s["size"]
        return flash, sram, ccm


# --------------------------------------------------------------------------- checks
def task_stacks(base):
    """Stack bytes of the system and stabilizer tasks from the firmware's config.h."""
    words = {"system": 2 * MIN_STACK_WORDS, "stabilizer": 3 * MIN_STACK_WORDS}
    cfg = os.path.join(base, "src", "config", "config.h") if base else ""
    if cfg and os.path.exists(cfg):
        text = open(cfg).read()
        for task, macro in (("system", "SYSTEM_TASK_STACKSIZE"), ("stabilizer", "STABILIZER_TASK_STACKSIZE")):
            m = re.search(rf"#define\s+{macro}\s+\(\s*(\d+)\s*\*\s*configMINIMAL_STACK_SIZE\s*\)", text)
            if not m:
                raise SystemExit(f"fw_check: {macro} not found as (N * configMINIMAL_STACK_SIZE) in {cfg}")
            words[task] = int(m.group(1)) * MIN_STACK_WORDS
    return {k: 4 * v for k, v in words.items()}


def check_stack(app_elf, stacks, report):
    print("stack (static bound of each entry point + firmware frames above it + context reserve):")
    dis = app_elf + ".dis"
    with open(dis, "w") as f:
        subprocess.run(["arm-none-eabi-objdump", "-d", "--no-show-raw-insn", app_elf], stdout=f, check=True)
    g = stack_bound.Graph(dis, stop=STOP)
    report.append("| entry point | task (stack) | firmware frames above | entry bound | budget | margin |")
    report.append("|---|---|---:|---:|---:|---:|")
    for entry, task, chain, what in ENTRIES:
        try:
            above = g.chain_frames(chain)
        except ValueError as e:
            check(False, f"{entry} on the {task} task: call chain {' → '.join(chain)}: {e}")
            continue
        fw = sum(b for _, b in above)
        total, path = g.peak(entry)
        budget = stacks[task] - fw - CONTEXT_RESERVE
        check(total <= budget,
              f"{entry} ({what}) on the {task} task ({stacks[task]} B): bound {total} B ≤ "
              f"{stacks[task]} − {fw} (firmware: {' → '.join(f'{f} {b}' for f, b in above)}) − "
              f"{CONTEXT_RESERVE} (context) = {budget} B; margin {budget - total} B")
        deepest = " → ".join(f"{f[:48]} {b}" for f, b in path[:12] if b)
        print(f"        deepest: {deepest}")
        report.append(f"| `{entry}` ({what}) | {task} ({stacks[task]} B) | {fw} B | {total} B | "
                      f"{budget} B | {budget - total} B |")


def map_definitions(path):
    """symbol → input file (archive(member) or object) that defines it, from a GNU ld map."""
    defs, cur_file = {}, None
    in_map = False
    for line in open(path, errors="replace"):
        if line.startswith("Linker script and memory map"):
            in_map = True
            continue
        if not in_map:
            continue
        m = re.match(r"^ (\S+)?\s+0x[0-9a-f]+\s+0x[0-9a-f]+\s+(\S+)\s*$", line)
        if m:
            cur_file = m.group(2)
            continue
        m = re.match(r"^ \S+\s*$", line)
        if m:  # a section name alone; its address line follows
            continue
        m = re.match(r"^\s+0x[0-9a-f]+\s+([A-Za-z_.$][\w.$]*)\s*$", line)
        if m and cur_file:
            defs.setdefault(m.group(1), cur_file)
    return defs


def member(f):
    """`/usr/.../libm.a(lib_a-sf_sin.o)` → `libm.a(lib_a-sf_sin.o)`."""
    return os.path.basename(f.split("(")[0]) + ("(" + f.split("(", 1)[1] if "(" in f else "")


def check_symbols(app_dir, stock_map, app_map, app_elf):
    print("symbols:")
    # (a) what the app's objects export to the firmware's link.
    obj = os.path.join(app_dir, "built-in.o")
    exported = sorted({s["name"] for s in Elf(obj).symbols
                       if s["bind"] in (1, 2) and s["shndx"] != 0 and s["name"]})
    bad = [s for s in exported if s not in OOT_EXPORTS and not s.startswith("rfr_")]
    ok_names = [s for s in exported if s not in bad]
    check(not bad, f"app exports {len(exported)} global symbols, {len(bad)} outside the OOT entry points, "
          f"appMain and rfr_*" + (f": {', '.join(bad[:12])}{' …' if len(bad) > 12 else ''}" if bad else
                                  f" ({', '.join(ok_names)})"))
    # (b) the firmware's C library stays newlib/libgcc.
    sd, ad = map_definitions(stock_map), map_definitions(app_map)
    lib = {s: f for s, f in sd.items() if member(f).split("(")[0] in LIB_ARCHIVES}
    missing = [s for s in LIBC_SYMBOLS if s not in lib]
    check(not missing, f"stock image takes {', '.join(LIBC_SYMBOLS)} from newlib/libgcc"
          + (f" (not found: {', '.join(missing)})" if missing else ""))
    moved = [(s, member(f), member(ad.get(s, "(not linked)"))) for s, f in sorted(lib.items())
             if s in ad and member(ad[s]) != member(f)]
    check(not moved, f"{len(lib)} symbols the stock image takes from newlib/libgcc: the app image takes "
          f"{len(moved)} of them elsewhere" + ("".join(f"\n          {s}: stock {a}, app {b}"
                                                       for s, a, b in moved[:15])))
    # (c) one libm: rfr's (the libm crate, host = target bits); not compiler_builtins' too.
    e = Elf(app_elf)
    funcs = [s for s in e.symbols if s["type"] == 2 and s["size"]]
    rust_libm = sum(s["size"] for s in funcs if "4libm4math" in s["name"])
    cb_math = [s for s in funcs if "compiler_builtins" in s["name"] and "math" in s["name"]]
    check(not cb_math, f"compiler_builtins' libm not linked ({sum(s['size'] for s in cb_math)} B in "
          f"{len(cb_math)} functions); rfr's libm crate: {rust_libm} B")
    return exported


def check_memory(stock_elf, app_elf, report):
    print("memory (app image − stock image):")
    (sf, ss, sc), (af, as_, ac) = Elf(stock_elf).memory(), Elf(app_elf).memory()
    df, dr = af - sf, (as_ + ac) - (ss + sc)
    check(df <= FLASH_BUDGET, f"flash {sf} → {af} B: +{df} B ≤ {FLASH_BUDGET} B (margin {FLASH_BUDGET - df} B)")
    check(dr <= RAM_BUDGET, f"RAM (SRAM {ss} → {as_}, CCM {sc} → {ac}) +{dr} B ≤ {RAM_BUDGET} B "
          f"(margin {RAM_BUDGET - dr} B)")
    report.append("")
    report.append("| image | flash | SRAM | CCM |")
    report.append("|---|---:|---:|---:|")
    report.append(f"| stock | {sf} B | {ss} B | {sc} B |")
    report.append(f"| with rfr | {af} B | {as_} B | {ac} B |")
    report.append(f"| delta (budget) | +{df} B (≤ {FLASH_BUDGET}) | +{dr} B SRAM + CCM (≤ {RAM_BUDGET}) | |")


def table(e, start, stop, entry_size, kind):
    """Groups of a param/log table: {group: [(name, type, address)]}."""
    a, b = e.symbol(start)["value"], e.symbol(stop)["value"]
    groups, cur = {}, None
    for addr in range(a, b, entry_size):
        raw = e.read(addr, entry_size)
        typ = raw[0]
        name_ptr, target = (struct.unpack_from("<II", raw, 4) if kind == "param"
                            else struct.unpack_from("<II", raw, 4))
        name = e.cstr(name_ptr)
        if typ & 0x80:
            if typ & 1:
                cur = name
                groups.setdefault(cur, [])
            else:
                cur = None
        elif cur is not None:
            groups[cur].append((name, typ, target))
    return groups


def declared(glue, macro):
    text = open(glue).read()
    m = re.search(rf"{macro}_GROUP_START\(rfr\)(.*?){macro}_GROUP_STOP\(rfr\)", text, re.S)
    return [n for n in re.findall(rf"{macro}_ADD\(\s*\w+\s*,\s*(\w+)\s*,", m.group(1))] if m else []


def check_tables(app_elf, glue):
    print("param/log tables:")
    e = Elf(app_elf)
    for kind, start, stop, size, sym in (("param", "_param_start", "_param_stop", 20, "rfr_params"),
                                         ("log", "_log_start", "_log_stop", 12, "rfr_log")):
        groups = table(e, start, stop, size, kind)
        want = declared(glue, kind.upper())
        got = groups.get("rfr", [])
        try:
            s = e.symbol(sym)
            inside = all(s["value"] <= t < s["value"] + s["size"] for _, _, t in got)
        except KeyError:
            inside = False  # no rfr_params / rfr_log in the image
        check(bool(want) and [n for n, _, _ in got] == want and inside,
              f".{kind}: group rfr with {len(got)} entries {'=' if [n for n, _, _ in got] == want else '≠'} "
              f"the {len(want)} rfr_app.c declares, all inside {sym}: {inside} "
              f"({len(groups)} groups in the table)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--stock", required=True, help="stock build folder (cf2.elf, cf2.map)")
    ap.add_argument("--app", required=True, help="app folder (built-in.o, build/cf2.elf, build/cf2.map)")
    ap.add_argument("--base", help="firmware tree (task stack sizes from its config.h)")
    ap.add_argument("--build-log", help="the app build's log (link warnings)")
    ap.add_argument("--report", help="write the figures as Markdown tables here")
    a = ap.parse_args()
    stock_elf, app_elf = os.path.join(a.stock, "cf2.elf"), os.path.join(a.app, "build", "cf2.elf")
    report = []
    check_stack(app_elf, task_stacks(a.base), report)
    check_symbols(a.app, os.path.join(a.stock, "cf2.map"), os.path.join(a.app, "build", "cf2.map"), app_elf)
    check_memory(stock_elf, app_elf, report)
    check_tables(app_elf, os.path.join(a.app, "src", "rfr_app.c"))
    if a.build_log:
        print("build:")
        warn = [line.strip() for line in open(a.build_log, errors="replace") if "warning:" in line]
        check(not warn, f"app build without warnings ({len(warn)})" + "".join(f"\n          {w}" for w in warn[:5]))
    if a.report:
        with open(a.report, "w") as f:
            f.write("\n".join(report) + "\n")
    print(f"fw-check: {len(failures)} check(s) failed" if failures else "fw-check: all checks passed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
