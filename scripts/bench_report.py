#!/usr/bin/env python3
"""The on-target benchmark report from the output of scripts/bench-target.sh.

    bench_report.py check  <run dir>                 # harness works: every component, 2 runs equal
    bench_report.py table  <run dir>                 # print the Markdown of the target section
    bench_report.py write  <run dir> BENCHMARKS.md [--criterion <dir>]

<run dir> holds, per run k = 1, 2: stdout.k (the firmware's `bench …` lines), counts.k
(the insncount plugin's region totals and per-address counts), plus bench.elf,
objdump.txt (arm-none-eabi-objdump -d -C), nm.txt (arm-none-eabi-nm -S -C --size-sort)
and machine.txt, all written by scripts/bench-target.sh.

`write` replaces the text between the `bench-target` markers of BENCHMARKS.md (inserting
them before the first `## ` section if missing) and, with --criterion, the text between
the `bench-host-all` markers (appended at the end if missing) with every criterion
estimate found; all other text of the file is kept as it is.

Cycle estimate: each executed instruction is priced with the Cortex-M4 timing of the ARM
Cortex-M4 Technical Reference Manual (ARM DDI 0439B, section 3.3.1, table 3-1) and the
FPU timing of its section 7.2.3 (table 7-1); see CYCLE_MODEL below. It is an estimate:
pipelining of neighbouring loads/stores, IT folding and the pipeline refill P (1–3) vary
on the real core, and flash wait states are modelled as hidden by the ART accelerator
(0 wait states) with a bound for every taken branch missing it.
"""
from __future__ import annotations

import json
import os
import re
import sys
from collections import defaultdict

CLOCK_HZ = 168_000_000
BUDGET = CLOCK_HZ // 1000  # cycles per 1 kHz tick
P_REFILL = 2  # pipeline refill after a taken branch, TRM: "P ... 1 to 3"; middle value
FLASH_WS = 5  # RM0090 table 10: 5 wait states at 168 MHz, 2.7–3.6 V

# Components the firmware must report (check mode); the report lists all it finds.
REQUIRED = [
    "overhead",
    "calibration/nop100",
    "calibration/vdiv10",
    "linalg/rfr/matmul9",
    "linalg/nalgebra/matmul9",
    "linalg/rfr/sandwich9",
    "linalg/nalgebra/sandwich9",
    "linalg/rfr/cholesky_solve9",
    "linalg/nalgebra/cholesky_solve9",
    "control/rfr/lee_step+power",
    "control/rfr/lee_step+power_compat",
    "estimators/rfr/mahony",
    "estimators/rfr/madgwick",
    "estimators/rfr/mekf_predict",
    "estimators/rfr/mekf_flow",
    "estimators/rfr/mekf_tof",
    "estimators/rfr/mekf_position",
    "estimators/rfr/mekf_finalize",
    "estimators/dense/mekf_predict",
    "estimators/dense/mekf_flow",
    "estimators/dense/mekf_tof",
    "estimators/dense/mekf_position",
    "estimators/dense/mekf_finalize",
    "planning/rfr/eval",
    "planning/rfr/flatness",
    "planning/rfr/eval+flatness",
    "planning/rfr/qp_course_resolve",
    "planning/rfr/qp_slalom_solve",
    "planning/rfr/qp_slalom_gate_resolve",
    "planning/rfr/qp_slalom_admm",
    "firmware/rfr/tick_1khz",
]
OSQP = "planning/osqp-c/qp_slalom_solve"  # required unless the run says it was not built
# The Crazyflie firmware's own C (firmware/stm32f405/cpeer): required unless the run says
# it was not built (bench-target.sh requires it when CI is set).
FIRMWARE_C = [
    "control/firmware-c/lee_step+power",
    "estimators/firmware-c/mahony",
    "estimators/firmware-c/madgwick",
    "estimators/firmware-c/kalman_predict+noise",
    "estimators/firmware-c/kalman_flow",
    "estimators/firmware-c/kalman_tof",
    "estimators/firmware-c/kalman_position",
    "estimators/firmware-c/kalman_finalize",
]
# rfr row → (its firmware-C peer, what the peer runs).
FW_PEERS = {
    "control/rfr/lee_step+power_compat": ("control/firmware-c/lee_step+power",
                                          "`controllerLee` + `powerDistribution` + `powerDistributionCap`"),
    "control/rfr/lee_step+power": ("control/firmware-c/lee_step+power",
                                   "the same (the C has no snap feed-forward)"),
    "estimators/rfr/mahony": ("estimators/firmware-c/mahony", "`sensfusion6UpdateQ`, Mahony build"),
    "estimators/rfr/madgwick": ("estimators/firmware-c/madgwick", "`sensfusion6UpdateQ`, Madgwick build"),
    "estimators/rfr/mekf_predict": ("estimators/firmware-c/kalman_predict+noise",
                                    "`kalmanCorePredict` + `kalmanCoreAddProcessNoise`"),
    "estimators/rfr/mekf_flow": ("estimators/firmware-c/kalman_flow", "`kalmanCoreUpdateWithFlow`"),
    "estimators/rfr/mekf_tof": ("estimators/firmware-c/kalman_tof", "`kalmanCoreUpdateWithTof`"),
    "estimators/rfr/mekf_position": ("estimators/firmware-c/kalman_position",
                                     "`kalmanCoreUpdateWithPosition`"),
    "estimators/rfr/mekf_finalize": ("estimators/firmware-c/kalman_finalize",
                                     "`kalmanCoreFinalize`"),
}
# Components whose measured function is called out of line from its closure (through a
# function pointer), so the report can also count the function alone, without the
# closure's argument handling: the complementary filters and their firmware-C peers
# (`sensfusion6UpdateQ`, the usual count of "the function alone").
ALONE = [
    "estimators/rfr/mahony",
    "estimators/rfr/madgwick",
    "estimators/firmware-c/mahony",
    "estimators/firmware-c/madgwick",
]
# Goals that are met today and therefore checked by `check` (CI's bench-target step):
# a regression past one of these limits fails. Keys are the goal texts' first words.
GATED = [
    "MEKF vs firmware C",
    "estimator per 10 ms cycle ≤ firmware C",
    "estimator per 10 ms cycle ≤ 5,600 instructions",
    "Lee step (full feed-forward) + power distribution ≤ 2,000",
    "Lee step (firmware-compatible) + power ≤ firmware C",
    "Mahony ≤ 144 instructions",
    "Mahony ≤ its firmware-C peer",
    "Madgwick ≤ its firmware-C peer",
    "full 1 kHz tick ≤ 3,000 instructions on average",
    "heaviest 1 kHz tick ≤ 12,000 instructions",
    "rfr MEKF ≥ 5× fewer instructions than the dense reference",
    "3-gate solve ≤ 2 ms",
    "QP gate re-solve ≤ 50,000 instructions: course",
]

DESCRIPTION = {
    "calibration/nop100": "calibration: 100 × `nop`",
    "calibration/vdiv10": "calibration: 10 × `vdiv.f32`",
    "linalg/rfr/matmul9": "9×9 matmul",
    "linalg/rfr/sandwich9": "9×9 A P Aᵀ (`sandwich_into`)",
    "linalg/rfr/cholesky_solve9": "9×9 Cholesky factor + solve",
    "control/rfr/lee_step+power": "Lee step (full feed-forward) + power distribution",
    "control/rfr/lee_step+power_compat": "Lee step (firmware-compatible feed-forward) + power distribution",
    "estimators/rfr/mahony": "Mahony update",
    "estimators/rfr/madgwick": "Madgwick update",
    "estimators/rfr/mekf_predict": "MEKF predict (F P Fᵀ + Q, mean)",
    "estimators/rfr/mekf_flow": "MEKF flow update (x and y scalars)",
    "estimators/rfr/mekf_tof": "MEKF ToF update (1 scalar)",
    "estimators/rfr/mekf_position": "MEKF position update (3 scalars)",
    "estimators/rfr/mekf_finalize": "MEKF attitude reset (`finalize`, once after a tick's updates)",
    "estimators/rfr/gen_predict_covariance": "↳ part: generated F P Fᵀ + Q alone",
    "estimators/rfr/gen_reset_covariance": "↳ part: generated reset G P Gᵀ alone",
    "estimators/rfr/gen_model_tof": "↳ part: generated ToF model h, H",
    "estimators/rfr/gen_model_position_x": "↳ part: generated position-x model h, H",
    "estimators/rfr/gen_model_flow_x": "↳ part: generated flow-x model h, H",
    "planning/rfr/eval": "trajectory eval (10 pieces)",
    "planning/rfr/flatness": "flatness map",
    "planning/rfr/eval+flatness": "trajectory eval + flatness",
    "planning/rfr/qp_course_resolve": "QP course: equality-only gate re-solve (KKT)",
    "planning/rfr/qp_slalom_solve": "QP slalom: 3-gate corridor solve (ADMM, 3 axes, cold)",
    "planning/rfr/qp_slalom_gate_resolve": "QP slalom: re-solve after a gate move (3 axes, warm start)",
    "planning/rfr/qp_slalom_admm": "QP slalom: ADMM only on the reduced QP (3 axes, cold, no polishing)",
    "firmware/rfr/tick_1khz": "full 1 kHz tick (queue + estimator + controller, ABI)",
}
PEERS = {
    "linalg/rfr/matmul9": "linalg/nalgebra/matmul9",
    "linalg/rfr/sandwich9": "linalg/nalgebra/sandwich9",
    "linalg/rfr/cholesky_solve9": "linalg/nalgebra/cholesky_solve9",
    "estimators/rfr/mekf_predict": "estimators/dense/mekf_predict",
    "estimators/rfr/mekf_flow": "estimators/dense/mekf_flow",
    "estimators/rfr/mekf_tof": "estimators/dense/mekf_tof",
    "estimators/rfr/mekf_position": "estimators/dense/mekf_position",
    "estimators/rfr/mekf_finalize": "estimators/dense/mekf_finalize",
    "planning/rfr/qp_slalom_admm": OSQP,
}
SCALARS = {"estimators/rfr/mekf_flow": 2, "estimators/rfr/mekf_tof": 1, "estimators/rfr/mekf_position": 3}

CONDS = {"eq", "ne", "cs", "cc", "hs", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le", "al"}


def strip_cond(m: str) -> str:
    """Removes a trailing condition code (instructions inside IT blocks)."""
    if len(m) > 2 and m[-2:] in CONDS:
        base = m[:-2]
        if base in {"b", "bl", "bx", "blx"} or base.startswith(("v", "ld", "st", "mov", "add", "sub", "it", "cmp", "and", "orr", "eor", "mul", "mvn", "lsl", "lsr", "asr")):
            return base
    return m


def reg_count(ops: str) -> int:
    """Registers in a {…} list, ranges counted (vpush {s16-s31} = 16)."""
    m = re.search(r"\{([^}]*)\}", ops)
    if not m:
        return 1
    n = 0
    for part in m.group(1).split(","):
        part = part.strip()
        r = re.match(r"([rsd])(\d+)\s*-\s*[rsd](\d+)", part)
        if r:
            k = int(r.group(3)) - int(r.group(2)) + 1
            n += 2 * k if r.group(1) == "d" else k
        elif part:
            n += 2 if part.startswith("d") else 1
    return max(n, 1)


def classify(mnem: str, ops: str) -> tuple[str, int, bool]:
    """(class, base cycles, is_branch) of one instruction; taken branches add P_REFILL."""
    m = mnem.lower().split(".")[0] if not mnem.lower().startswith("v") else mnem.lower()
    m = m.replace(".w", "").replace(".n", "")
    if m.startswith("v"):
        v = strip_cond(m.split(".")[0])
        if v in ("vdiv", "vsqrt"):
            return "fpu div/sqrt", 14, False
        if v in ("vmla", "vmls", "vnmla", "vnmls", "vfma", "vfms", "vfnma", "vfnms"):
            return "fpu mac", 3, False
        if v in ("vldr", "vstr"):
            return "fpu load/store", 2, False
        if v in ("vldm", "vldmia", "vldmdb", "vstm", "vstmia", "vstmdb", "vpush", "vpop"):
            return "fpu load/store", 1 + reg_count(ops), False
        if v == "vmov":
            regs = re.findall(r"\b[rs]\d+\b", ops)
            if len(regs) == 4:
                return "fpu move", 2, False
            return "fpu move", 1, False
        return "fpu arith", 1, False
    base = strip_cond(m)
    if base in ("b", "bl", "blx", "bx") or (m.startswith("b") and m[1:] in CONDS):
        return "branch", 1, True
    if base in ("cbz", "cbnz"):
        return "branch", 1, True
    if base in ("tbb", "tbh"):
        return "branch", 2, True
    if base.startswith("pop") or base.startswith("ldm"):
        is_pc = "pc" in ops
        return ("load multiple", 1 + reg_count(ops), is_pc)
    if base.startswith("push") or base.startswith("stm"):
        return "store multiple", 1 + reg_count(ops), False
    if base.startswith("ldrd") or base.startswith("strd"):
        return ("load" if base.startswith("ld") else "store"), 3, False
    if base.startswith("ldr"):
        return "load", 2, ops.split(",")[0].strip() == "pc"
    if base.startswith("str"):
        return "store", 2, False
    if base in ("sdiv", "udiv"):
        return "int div", 7, False  # TRM: 2–12 cycles, data dependent; middle value
    if base in ("mla", "mls"):
        return "int mul", 2, False
    if base.startswith(("mul", "smull", "umull", "smlal", "umlal", "smul", "smla")):
        return "int mul", 1, False
    if re.fullmatch(r"it[et]{0,3}", base):
        return "it", 1, False
    return "alu", 1, False


CYCLE_MODEL = """| class | cycles | source |
|---|---:|---|
| ALU, move, compare, shift, `it` | 1 | TRM table 3-1 (IT may fold to 0) |
| `mul` / `mla`, `mls` / `smull` family | 1 / 2 / 1 | TRM table 3-1 |
| `sdiv`, `udiv` | 7 (2–12) | TRM table 3-1, data dependent |
| `ldr*`, `str*` (single) | 2 | TRM table 3-1 (neighbours can pipeline to 1) |
| `ldrd`, `strd` | 3 | TRM table 3-1 |
| `ldm`/`pop`, `stm`/`push` (N registers) | 1 + N | TRM table 3-1 |
| branch not taken / taken (`b`, `bl`, `bx`, `cbz`, `pop {pc}`) | 1 / 1 + P | TRM table 3-1, P = 2 (1–3) |
| `tbb`, `tbh` | 2 + P | TRM table 3-1 |
| `vadd`, `vsub`, `vmul`, `vnmul`, `vabs`, `vneg`, `vcmp`, `vcvt`, `vmrs` | 1 | TRM table 7-1 |
| `vmla`, `vmls`, `vfma`, `vfms` (and negated forms) | 3 | TRM table 7-1 |
| `vdiv.f32`, `vsqrt.f32` | 14 | TRM table 7-1 |
| `vldr`, `vstr` / `vldm`, `vstm`, `vpush`, `vpop` (N words) | 2 / 1 + N | TRM table 7-1 |
| `vmov` core ↔ FPU (one / two registers) | 1 / 2 | TRM table 7-1 |
"""


def parse_objdump(path: str):
    """addr → (mnemonic, operands, function)."""
    insns = {}
    func = "?"
    hdr = re.compile(r"^([0-9a-f]{8}) <(.*)>:$")
    line_re = re.compile(r"^\s*([0-9a-f]+):\s+(?:[0-9a-f]{4}(?: [0-9a-f]{4})?\s+)?(\S+)\s*(.*)$")
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            h = hdr.match(line)
            if h:
                func = h.group(2)
                continue
            m = line_re.match(line)
            if m:
                ops = m.group(3).split(";")[0].strip()
                insns[int(m.group(1), 16)] = (m.group(2), ops, func)
    return insns


def parse_nm(path: str):
    """function name → size (text symbols)."""
    sizes = {}
    with open(path) as f:
        for line in f:
            parts = line.rstrip("\n").split(" ", 3)
            if len(parts) == 4 and parts[2] in ("t", "T", "W", "w"):
                sizes[parts[3]] = int(parts[1], 16)
    return sizes


def parse_nm_all(path: str):
    """[(name, size, type letter)] of every sized symbol."""
    out = []
    with open(path) as f:
        for line in f:
            parts = line.rstrip("\n").split(" ", 3)
            if len(parts) == 4:
                out.append((parts[3], int(parts[1], 16), parts[2]))
    return out


def parse_run(stdout_path: str, counts_path: str):
    """[(name, fields, region totals, {addr: (execs, taken)})] in firmware order."""
    lines = []
    with open(stdout_path) as f:
        for line in f:
            if line.startswith("bench "):
                toks = line.split()
                fields = dict(t.split("=", 1) for t in toks[2:] if "=" in t)
                lines.append((toks[1], fields))
    blocks = []
    regions: list[int] = []
    cur = None
    with open(counts_path) as f:
        for line in f:
            t = line.split()
            if not t:
                continue
            if t[0] == "r":
                regions.append(int(t[1]))
            elif t[0] == "flush":
                cur = {}
            elif t[0] == "end":
                blocks.append((regions, cur))
                regions, cur = [], None
            elif t[0] == "outside":
                if cur is not None:
                    cur["outside"] = (int(t[1]), 0)
            elif cur is not None and len(t) == 3:
                cur[int(t[0], 16)] = (int(t[1]), int(t[2]))
    if len(lines) != len(blocks):
        raise SystemExit(f"bench_report: {len(lines)} bench lines but {len(blocks)} plugin flushes")
    return [(n, fl, r, c) for (n, fl), (r, c) in zip(lines, blocks)]


def _price(counts, insns, skip=None):
    """(cycles, bound, mix, functions) summed over per-address counts; `skip(function)`
    leaves out the instructions of the functions it is true for."""
    mix = defaultdict(float)
    cycles = worst = 0.0
    funcs = set()
    for a, (e, t) in counts.items():
        if a == "outside":
            mix["outside flash"] += e
            cycles += e
            worst += e
            continue
        mnem, ops, func = insns.get(a, ("?", "", "?"))
        if skip is not None and skip(func):
            continue
        cls, base, br = classify(mnem, ops)
        mix[cls] += e
        c = e * base + (t * P_REFILL if br else 0.0)
        cycles += c
        worst += c + (t * FLASH_WS if br else 0.0)
        funcs.add(func)
    return cycles, worst, mix, funcs


def analyse(run, insns, sizes):
    """Per component: instructions/call, cycles, mix, flash — minus the harness path.

    The harness path (the `overhead` component: an empty call through `Bench::call`) is
    subtracted per call from the region totals, from the priced cycles and from the mix,
    so a component's figures are those of its closure (the component and its inputs'
    loads) and everything it calls."""
    over = next((c for c in run if c[0] == "overhead"), None)
    if over is None:
        raise SystemExit("bench_report: no overhead component")
    o_calls = len(over[2])
    o_insn = sum(over[2]) / o_calls
    o_cyc, o_worst, o_mix, harness_funcs = _price(over[3], insns)
    o_cyc, o_worst = o_cyc / o_calls, o_worst / o_calls
    o_mix = {k: v / o_calls for k, v in o_mix.items()}
    o_stack = int(over[1].get("stack", 0))
    # the empty closure itself is not harness code shared with the components
    harness_funcs = {f for f in harness_funcs if "{{closure}}" not in f}
    out = {}
    for name, fields, regions, counts in run:
        calls = len(regions)
        if calls == 0:
            continue
        cycles, worst, mix, funcs = _price(counts, insns)
        per = [r - o_insn for r in regions]
        dwt = fields.get("cycles", "-")
        alone = None
        if name in ALONE:
            # The called function alone: every instruction outside the harness and the
            # component's closure (its argument loads and the indirect call).
            def skip(f):
                return f in harness_funcs or "{{closure}}" in f
            a_cyc, _, a_mix, _ = _price(counts, insns, skip)
            if sum(a_mix.values()) > 0:  # nothing out of line: the closure inlined it
                alone = {"insn": sum(a_mix.values()) / calls, "cycles": a_cyc / calls,
                         "mix": {k: v / calls for k, v in a_mix.items()}}
        out[name] = {
            "alone": alone,
            "calls": calls,
            "insn": sum(per) / calls,
            "min": min(per),
            "max": max(per),
            "cycles": cycles / calls - o_cyc,
            "worst": worst / calls - o_worst,
            "mix": {k: v / calls - o_mix.get(k, 0.0) for k, v in mix.items()},
            "stack": max(int(fields.get("stack", 0)) - o_stack, 0),
            "state": int(fields.get("state", 0)),
            "flash": sum(sizes.get(f, 0) for f in funcs - harness_funcs),
            "fields": fields,
            "dwt": (int(dwt) / calls) if dwt.isdigit() else None,
        }
    out["overhead"]["harness"] = o_insn
    if out["overhead"]["dwt"] is not None:
        for r in out.values():
            r["dwt"] -= out["overhead"]["dwt"] if r is not out["overhead"] else 0.0
    return out


MIX_CLASSES = ["alu", "load", "store", "load multiple", "store multiple", "branch", "it", "int mul",
               "int div", "fpu arith", "fpu mac", "fpu div/sqrt", "fpu load/store", "fpu move"]


def fmt_int(x: float) -> str:
    return f"{x:,.0f}"


def pct(c: float) -> str:
    return f"{100.0 * c / BUDGET:.2f} %"


def goals(res) -> list[tuple[str, str, str, str]]:
    """(goal, measured, verdict, by how much)."""
    rows = []

    def verdict(ok: bool, margin: str) -> tuple[str, str]:
        return ("met" if ok else "**missed**", margin)

    def fw(name):
        return res.get(FW_PEERS[name][0]) if name in FW_PEERS else None

    lee, lc = res.get("control/rfr/lee_step+power"), res.get("control/rfr/lee_step+power_compat")
    if lee:
        rows.append(("Lee step (full feed-forward) + power distribution ≤ 2,000 instructions",
                     fmt_int(lee["insn"]), *verdict(lee["insn"] <= 2000, f"{lee['insn'] / 2000:.2f}× the limit")))
    if lc and fw("control/rfr/lee_step+power_compat"):
        c = fw("control/rfr/lee_step+power_compat")
        rows.append(("Lee step (firmware-compatible) + power ≤ firmware C (`controllerLee` + power)",
                     f"{fmt_int(lc['insn'])} vs {fmt_int(c['insn'])}",
                     *verdict(lc["insn"] <= c["insn"], f"{lc['insn'] / c['insn']:.2f}× the C")))
    for n, label, limit in (("estimators/rfr/mahony", "Mahony", 144), ("estimators/rfr/madgwick", "Madgwick", None)):
        m, mc = res.get(n), fw(n)
        ma = m and m["alone"]
        if ma and limit:
            rows.append((f"{label} ≤ {limit} instructions (the update function alone, counted like the "
                         "firmware's `sensfusion6UpdateQ` alone; the whole harness call is the peer row)", fmt_int(ma["insn"]),
                         *verdict(ma["insn"] <= limit, f"{ma['insn'] / limit:.2f}× the limit")))
        if ma and mc and mc["alone"]:
            ca = mc["alone"]
            rows.append((f"{label} ≤ its firmware-C peer, function alone (`update` vs `sensfusion6UpdateQ`, "
                         "callees included)", f"{fmt_int(ma['insn'])} vs {fmt_int(ca['insn'])}",
                         *verdict(ma["insn"] <= ca["insn"], f"{ma['insn'] / ca['insn']:.2f}× the C")))
        if m and mc:
            rows.append((f"{label} ≤ its firmware-C peer, whole harness call (closure: argument loads + "
                         "indirect call + function)", f"{fmt_int(m['insn'])} vs {fmt_int(mc['insn'])}",
                         *verdict(m["insn"] <= mc["insn"], f"{m['insn'] / mc['insn']:.2f}× the C")))
    for n in ("estimators/rfr/mekf_predict", "estimators/rfr/mekf_flow", "estimators/rfr/mekf_tof",
              "estimators/rfr/mekf_position"):
        r, c = res.get(n), fw(n)
        if r and c:
            rows.append((f"MEKF vs firmware C: {n.split('/')[-1]} ≤ {FW_PEERS[n][1]}",
                         f"{fmt_int(r['insn'])} vs {fmt_int(c['insn'])}",
                         *verdict(r["insn"] <= c["insn"], f"{c['insn'] / r['insn']:.2f}× fewer")))
    cyc = cycle_totals(res)
    if cyc:
        rr, cc = cyc
        rows.append(("estimator per 10 ms cycle ≤ firmware C (predict + flow + ToF + rfr's resets: "
                     "`finalize` × its calls per prediction; "
                     "C: predict + noise + flow + ToF + finalize)",
                     f"{fmt_int(rr)} vs {fmt_int(cc)}",
                     *verdict(rr <= cc, f"{cc / rr:.1f}× fewer")))
        rows.append(("estimator per 10 ms cycle ≤ 5,600 instructions", fmt_int(rr),
                     *verdict(rr <= 5600, f"{rr / 5600:.2f}× the limit")))

    t = res.get("firmware/rfr/tick_1khz")
    if t:
        rows.append(("full 1 kHz tick ≤ 3,000 instructions on average", fmt_int(t["insn"]),
                     *verdict(t["insn"] <= 3000, f"{t['insn'] / 3000:.2f}× the limit")))
        rows.append(("heaviest 1 kHz tick ≤ 12,000 instructions", fmt_int(t["max"]),
                     *verdict(t["max"] <= 12000, f"{t['max'] / 12000:.2f}× the limit")))
        ok = t["cycles"] <= 0.05 * BUDGET
        rows.append(("full 1 kHz tick ≤ 5 % of 168 MHz (≤ 8,400 cycles est.), mean tick",
                     f"{fmt_int(t['cycles'])} cycles est. ({pct(t['cycles'])}); "
                     f"{fmt_int(t['insn'])} instructions; heaviest tick {fmt_int(t['max'])} instructions",
                     *verdict(ok, f"{t['cycles'] / 8400:.2f}× the limit")))
    p = res.get("estimators/rfr/mekf_predict")
    if p:
        rows.append(("MEKF predict ≤ 1,500 instructions", f"{fmt_int(p['insn'])}",
                     *verdict(p["insn"] <= 1500, f"{p['insn'] / 1500:.2f}× the limit")))
    for n, k in SCALARS.items():
        r = res.get(n)
        if r:
            per = r["insn"] / k
            rows.append((f"each scalar update ≤ 600 instructions: {n.split('/')[-1]} "
                         f"({k} scalar{'s' if k > 1 else ''}, per scalar; the reset is `mekf_finalize`)",
                         f"{fmt_int(per)} per scalar ({fmt_int(r['insn'])} per call)",
                         *verdict(per <= 600, f"{per / 600:.2f}× the limit")))
    # rfr vs dense over the recording (1 s: 100 predictions and the recorded updates).
    tot_r = tot_d = 0.0
    for n, d in PEERS.items():
        if n.startswith("estimators/") and n in res and d in res:
            tot_r += res[n]["insn"] * res[n]["calls"]
            tot_d += res[d]["insn"] * res[d]["calls"]
    if tot_r:
        ratio = tot_d / tot_r
        rows.append(("rfr MEKF ≥ 5× fewer instructions than the dense reference "
                     "(whole recording: predictions, all updates and resets)",
                     f"{ratio:.3f}× fewer ({fmt_int(tot_r)} vs {fmt_int(tot_d)} instructions)",
                     *verdict(ratio >= 5.0, f"{ratio / 5.0:.3f}× the target ratio")))
    r, o = res.get("planning/rfr/qp_slalom_admm"), res.get(OSQP)
    if r and o and int(o["fields"].get("iterations", 0)) > 0:
        ri = r["insn"] * r["calls"] / int(r["fields"]["iterations"])
        oi = o["insn"] * o["calls"] / int(o["fields"]["iterations"])
        rc = r["cycles"] * r["calls"] / int(r["fields"]["iterations"])
        oc = o["cycles"] * o["calls"] / int(o["fields"]["iterations"])
        rows.append(("generated QP ≤ OSQP's generated C per iteration (slalom, reduced QP, f32)",
                     f"{fmt_int(ri)} vs {fmt_int(oi)} instructions per iteration "
                     f"({fmt_int(rc)} vs {fmt_int(oc)} cycles est.)",
                     *verdict(ri <= oi, f"{ri / oi:.2f}× OSQP C")))
    else:
        rows.append(("generated QP ≤ OSQP's generated C per iteration", "OSQP C not built in this run",
                     "not measured", "—"))
    if t:
        dense = max((res[n]["stack"] for n in res if n.startswith("estimators/dense/")), default=0)
        rows.append(("the stabilizer-task code fits the Crazyflie's ≈1.8 KB stabilizer stack "
                     "(peak of one tick, harness frames excluded)",
                     f"{t['stack']} B per tick (dense nalgebra MEKF peer: up to {dense} B)",
                     *verdict(t["stack"] <= 1800, f"{t['stack'] / 1800:.2f}× the stack")))
    s = res.get("planning/rfr/qp_slalom_solve")
    if s:
        ms = s["cycles"] / CLOCK_HZ * 1e3
        rows.append(("3-gate solve ≤ 2 ms (slalom, cold start, 3 axes)",
                     f"{ms:.2f} ms est. ({fmt_int(s['cycles'])} cycles, {fmt_int(s['insn'])} instructions)",
                     *verdict(ms <= 2.0, f"{ms / 2.0:.2f}× the limit")))
    for n, what in (("planning/rfr/qp_course_resolve", "course (equality-only, direct KKT solve)"),
                    ("planning/rfr/qp_slalom_gate_resolve", "slalom (corridors, ADMM warm start)")):
        r = res.get(n)
        if r:
            rows.append((f"QP gate re-solve ≤ 50,000 instructions: {what}, 3 axes",
                         f"{fmt_int(r['insn'])} (max {fmt_int(r['max'])}; {fmt_int(r['cycles'])} cycles est.)",
                         *verdict(r["max"] <= 50_000, f"{r['max'] / 50_000:.2f}× the limit")))
    return rows


def cycle_totals(res):
    """(rfr, firmware C) instructions of one 10 ms estimator cycle: one prediction, one
    flow and one ToF update (one 10 ms cycle), rfr's resets (`finalize`'s mean times its
    calls per prediction over the recording), the C's process noise and finalize."""
    need = ["estimators/rfr/mekf_predict", "estimators/rfr/mekf_flow", "estimators/rfr/mekf_tof",
            "estimators/firmware-c/kalman_predict+noise", "estimators/firmware-c/kalman_flow",
            "estimators/firmware-c/kalman_tof", "estimators/firmware-c/kalman_finalize"]
    fin = "estimators/rfr/mekf_finalize"
    if not all(n in res for n in need + [fin]):
        return None
    r = sum(res[n]["insn"] for n in need[:3])
    # rfr resets after each tick with updates: the recording's resets per prediction.
    pred = res[need[0]]["calls"]
    r += res[fin]["insn"] * res[fin]["calls"] / pred
    c = sum(res[n]["insn"] for n in need[3:])
    return r, c


def firmware_c_markdown(res, machine: str) -> list[str]:
    o = ["### Against the Crazyflie firmware's own C (same firmware, same run, same inputs)\n"]
    note = next((line for line in machine.splitlines() if line.startswith("firmware C:")), "")
    if not any(n in res for n in FIRMWARE_C):
        o.append(f"Not measured in this run ({note.removeprefix('firmware C: ')}).\n")
        return o
    o.append("The firmware's sources are compiled at benchmark time from the snapshot "
             "(`../shared/vendor`, never committed) by `firmware/stm32f405/cpeer/build.py` with "
             "the firmware's own flags (`-Os`, its Makefile's and Kbuild's flags, autoconf.h from "
             "`cf2_defconfig`; stubs only for the param/log/debug macros), with newlib's libm and "
             "libgcc as the firmware links them, and called through the same harness on the same "
             "inputs as the rfr rows (converted to the firmware's units outside the measured "
             "call; a shim loads the firmware's structs beforehand). The firmware's "
             "`controllerLee` has no snap (angular-acceleration) feed-forward: its like-for-like "
             "rfr row is the firmware-compatible mode. Both reset the attitude once after a loop's "
             "updates (rfr's `finalize`, the C's `kalmanCoreFinalize`, each its own row); rfr's "
             "row is measured after every tick with a measurement, the C's once per prediction.\n")
    o.append(f"Build: {note.removeprefix('firmware C: ')}\n")
    o.append("| rfr | firmware C peer | rfr instructions | C instructions | C / rfr | cycles est. C / rfr | stack rfr / C B |")
    o.append("|---|---|---:|---:|---:|---:|---:|")
    for a, (b, what) in FW_PEERS.items():
        if a in res and b in res:
            ra, rb = res[a], res[b]
            o.append(f"| `{a}` | {what} (`{b}`) | {fmt_int(ra['insn'])} | {fmt_int(rb['insn'])} | "
                     f"{rb['insn'] / ra['insn']:.2f}× | {rb['cycles'] / ra['cycles']:.2f}× | {ra['stack']} / {rb['stack']} |")
    alone = [(a, FW_PEERS[a]) for a in ALONE if a in FW_PEERS and a in res and FW_PEERS[a][0] in res
             and res[a]["alone"] and res[FW_PEERS[a][0]]["alone"]]
    cyc = cycle_totals(res)
    if cyc:
        rr, cc = cyc
        o.append(f"| estimator, one 10 ms cycle (predict, flow, ToF, rfr's resets per cycle) | + noise + finalize | {fmt_int(rr)} | "
                 f"{fmt_int(cc)} | {cc / rr:.2f}× | — | — |")
    o.append("")
    if alone:
        o.append("The complementary filters' rows above are whole harness calls: the closure loads the "
                 "inputs (rfr: two vector pointers and `dt`; C: seven floats into s0–s6) and calls the "
                 "update through a function pointer. The update functions alone (every instruction "
                 "executed outside the closure and the harness, callees included: rfr's "
                 "`Mahony::<f32>::update` / `Madgwick::<f32>::update`, the C's `sensfusion6UpdateQ` "
                 "with its `invSqrt`):\n")
        o.append("| rfr function | C function | rfr instructions | C instructions | C / rfr | cycles est. rfr | cycles est. C | C / rfr cycles |")
        o.append("|---|---|---:|---:|---:|---:|---:|---:|")
        for a, (b, what) in alone:
            ra, rb = res[a]["alone"], res[b]["alone"]
            o.append(f"| `{a}` | {what} | {fmt_int(ra['insn'])} | {fmt_int(rb['insn'])} | "
                     f"{rb['insn'] / ra['insn']:.2f}× | {fmt_int(ra['cycles'])} | {fmt_int(rb['cycles'])} | "
                     f"{rb['cycles'] / ra['cycles']:.2f}× |")
        o.append("")
        classes = [c for c in MIX_CLASSES if any(res[x]["alone"]["mix"].get(c, 0.0) >= 0.5
                                                 for a, (b, _) in alone for x in (a, b))]
        o.append("Their instruction mix (per call, the function alone):\n")
        o.append("| function | " + " | ".join(classes) + " |")
        o.append("|---|" + "---:|" * len(classes))
        for a, (b, _) in alone:
            for x in (a, b):
                o.append(f"| `{x}` | " + " | ".join(fmt_int(res[x]["alone"]["mix"].get(c, 0.0)) for c in classes) + " |")
        o.append("")
    return o


def memory_note(nm_all, res) -> str:
    rfr_tab = sum(sz for n, sz, t in nm_all if n.startswith("qp_problems::qp_slalom::") and t in "rR")
    osqp = [(n, sz, t) for n, sz, t in nm_all if n.startswith("qp_") and not n.startswith("qp_problems::")]
    osqp_d = sum(sz for n, sz, t in osqp if t in "dD")
    osqp_b = sum(sz for n, sz, t in osqp if t in "bB")
    st = res.get("planning/rfr/qp_slalom_solve", {}).get("state", 0)
    sa = res.get("planning/rfr/qp_slalom_admm", {}).get("state", 0)
    fw = sum(sz for n, sz, t in nm_all if n.startswith("firmware::app::") and t in "dDbB")
    out = (f"rfr keeps its generated tables in flash (`qp_problems::qp_slalom::*`, "
           f"{fmt_int(rfr_tab)} B read-only, shared by both rfr rows) and its iterates in the "
           f"solver object ({fmt_int(sa)} B for one `Admm`, {fmt_int(st)} B for the 3-axis "
           f"`ReducedSolver` and the `Problem`); ")
    if osqp_d or osqp_b:
        out += (f"OSQP's generated workspace lives in RAM: {fmt_int(osqp_d)} B initialised data "
                f"(`qp_*` in .data, also stored in flash as the initialiser) + {fmt_int(osqp_b)} B "
                f".bss, one axis at a time. ")
    if fw:
        out += f"The firmware ABI's state (estimator + controller statics, the 1 kHz tick's RAM): {fmt_int(fw)} B."
    return out


def target_markdown(res, machine: str, repeat: str, mem: str = "") -> str:
    o = []
    o.append("## Target: Cortex-M4F (STM32F405) instruction counts and cycle estimates\n")
    o.append("Regenerate (the whole file: `bash scripts/bench-report.sh`; this section only, in "
             "about a minute):\n")
    o.append("    bash scripts/bench-report.sh --target-only\n")
    o.append("which runs `bash scripts/bench-target.sh <run dir>` (builds the plugin, generates and "
             "cross-compiles OSQP's C with `.venv/bin/python scripts/bench_osqp_c.py`, builds "
             "the firmware with `cargo rustc --release --bin bench --features osqp-c` in "
             "`firmware/stm32f405`, runs QEMU twice, checks) and then "
             "`python3 scripts/bench_report.py write <run dir> BENCHMARKS.md`. CI runs "
             "`scripts/bench-target.sh` once per pipeline (step `bench-target` of "
             "`scripts/test.sh`).\n")
    o.append("What runs: `firmware/stm32f405/src/bin/bench.rs` (release, fat LTO, "
             "`-C target-cpu=cortex-m4`, thumbv7em-none-eabihf) on QEMU `-M netduinoplus2` "
             "with the TCG plugin `scripts/bench-target/insncount.c`, which counts the "
             "instructions executed per address between the firmware's `rfr_bench_begin` / "
             "`rfr_bench_end` markers (one region per call). Inputs: the recorded simulated "
             "figure-8 of the on-target tests (IMU 1 kHz, flow, ToF, motion capture) replayed "
             "through the filters and the firmware ABI; the host benchmarks' generators for "
             "controller, trajectory and matrix inputs; the generated QP problems. "
             "The harness's own path (the empty call, "
             f"{fmt_int(res['overhead']['harness'])} instructions) is subtracted from every call; "
             "`calibration/*` are known sequences (100 `nop`, 10 `vdiv.f32`) that the CI check "
             "requires to come out at exactly 100 / 10 instructions and 100 / 140 cycles est.\n")
    o.append(f"Repeatability: {repeat}\n")
    o.append("* **instructions**: exact count per call under QEMU (mean over the calls; min–max);\n"
             "* **cycles est.**: each executed instruction priced with the Cortex-M4 timing table "
             "below, taken branches from the plugin's branch trace — an **estimate**, not a "
             "measurement; *bound* adds 5 flash wait states to every taken branch (the ART "
             "cache missing every branch target);\n"
             "* **µs** at 168 MHz and **% of the 1 kHz budget** (168,000 cycles) from the estimate;\n"
             "* **stack**: peak depth of one call by stack painting (8 KB below SP, every 16th "
             "call), harness frames subtracted; **state**: `size_of` the component's object; "
             "**flash**: bytes of the functions executed by the component (from `nm -S`; "
             "shared callees counted for each component that runs them, read-only tables "
             "not included).\n")
    has_dwt = any(r.get("dwt") is not None for r in res.values())
    o.append("| component | calls | instructions | min–max | cycles est. | bound | µs @168 MHz | % of 1 kHz | stack B | state B | flash B |"
             + (" DWT cycles |" if has_dwt else ""))
    o.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|" + ("---:|" if has_dwt else ""))
    for name, r in res.items():
        if name == "overhead":
            continue
        desc = DESCRIPTION.get(name, name)
        if "/nalgebra/" in name or "/dense/" in name or "/osqp-c/" in name or "/firmware-c/" in name:
            desc = (name.replace("linalg/nalgebra/", "nalgebra ")
                    .replace("estimators/dense/", "dense nalgebra MEKF ")
                    .replace("planning/osqp-c/", "OSQP generated C ")
                    .replace("control/firmware-c/", "Crazyflie firmware C ")
                    .replace("estimators/firmware-c/", "Crazyflie firmware C "))
            desc = "↳ peer: " + desc
        else:
            desc = f"{desc} (`{name}`)"
        o.append(f"| {desc} | {r['calls']} | {fmt_int(r['insn'])} | {fmt_int(r['min'])}–{fmt_int(r['max'])} | "
                 f"{fmt_int(r['cycles'])} | {fmt_int(r['worst'])} | {r['cycles'] / 168:.1f} | {pct(r['cycles'])} | "
                 f"{r['stack']} | {r['state'] or '—'} | {fmt_int(r['flash'])} |"
                 + (f" {fmt_int(r['dwt'])} |" if has_dwt else ""))
    o.append("")
    o.append("### Ratios to the peers (same firmware, same run, same counter)\n")
    o.append("| rfr | peer | rfr instructions | peer instructions | peer / rfr | cycles est. peer / rfr | stack rfr / peer B | flash rfr / peer B |")
    o.append("|---|---|---:|---:|---:|---:|---:|---:|")
    for a, b in PEERS.items():
        if a in res and b in res:
            ra, rb = res[a], res[b]
            o.append(f"| `{a}` | `{b}` | {fmt_int(ra['insn'])} | {fmt_int(rb['insn'])} | {rb['insn'] / ra['insn']:.2f}× | "
                     f"{rb['cycles'] / ra['cycles']:.2f}× | {ra['stack']} / {rb['stack']} | {fmt_int(ra['flash'])} / {fmt_int(rb['flash'])} |")
    o.append("")
    o.extend(firmware_c_markdown(res, machine))
    o.append("The dense peer (`benches/dense-mekf`) computes `F P Fᵀ + Q`, the scalar update "
             "`(kH − I) P (kH − I)ᵀ + k r kᵀ` and the reset `G P Gᵀ` with dense nalgebra 9×9 "
             "products, as the Crazyflie firmware's kalman core does with `arm_mat_mult_f32`; it "
             "uses rfr's generated models (F, H, mean propagation), and its host tests check "
             "that it gives rfr's covariance. No peer exists on the target for the "
             "trajectory code (the `ahrs` crate needs std); the controller's and the complementary "
             "filters' peers are the firmware's C (above); the QP's peer is OSQP's generated C (below).\n")
    qrows = []
    for n, label in (("planning/rfr/qp_slalom_solve", "rfr `ReducedSolver::solve` (bounds G·b, ADMM with polishing, recovery X·b + Z·ξ)"),
                     ("planning/rfr/qp_slalom_admm", "rfr `Admm` only (reduced bounds given, no polishing)"),
                     (OSQP, "OSQP 1.1.3 generated C (`osqp_update_data_vec` + `osqp_cold_start` + `osqp_solve`)")):
        q = res.get(n)
        if not q:
            continue
        it = int(q["fields"].get("iterations", 0))
        # a polished solve may end before the first iteration: no per-iteration figure
        per_it = fmt_int(q["insn"] * q["calls"] / it) if it > 0 else "—"
        per_itc = fmt_int(q["cycles"] * q["calls"] / it) if it > 0 else "—"
        qrows.append(f"| {label} | {q['fields'].get('iter_x')}, {q['fields'].get('iter_y')}, {q['fields'].get('iter_z')} | "
                     f"{fmt_int(q['insn'])} | {fmt_int(q['cycles'])} | {q['cycles'] / 168:.0f} | {per_it} | "
                     f"{per_itc} | {q['stack']} | {fmt_int(q['flash'])} |")
    if qrows:
        o.append("### QP: rfr's generated solver vs OSQP's generated C (slalom, 3 gates, f32, cold start)\n")
        o.append("Both solve the same reduced QP (13 variables, 48 rows per axis, equalities "
                 "eliminated by rfr's generator) with the same ρ, σ, α, ε = 1e-4 and termination "
                 "check every 5 iterations. Per iteration = per solve / iterations, so it includes "
                 "each solve's set-up share. OSQP's C is generated and cross-compiled at benchmark "
                 "time by `scripts/bench_osqp_c.py` (osqp `codegen()`, embedded mode 1, float; "
                 "arm-none-eabi-gcc -O2 -mcpu=cortex-m4 -mthumb -mfloat-abi=hard "
                 "-mfpu=fpv4-sp-d16) and linked into the same firmware; nothing of it is committed.\n")
        o.append("| solver | iterations x, y, z (4 solves) | instructions / solve | cycles est. / solve | µs | instructions / iteration | cycles est. / iteration | stack B | flash (code) B |")
        o.append("|---|---|---:|---:|---:|---:|---:|---:|---:|")
        o.extend(qrows)
        o.append("")
        if mem:
            o.append("Memory of the two solvers (from `nm -S` of the benchmark ELF): " + mem + "\n")
    pr, gp = res.get("estimators/rfr/mekf_predict"), res.get("estimators/rfr/gen_predict_covariance")
    tf, gr, gm = (res.get("estimators/rfr/mekf_tof"), res.get("estimators/rfr/gen_reset_covariance"),
                  res.get("estimators/rfr/gen_model_tof"))
    if pr and gp and tf and gr and gm:
        o.append("Where rfr's MEKF instructions go (the `↳ part` rows): of a prediction's "
                 f"{fmt_int(pr['insn'])} instructions the generated `F P Fᵀ + Q` takes "
                 f"{fmt_int(gp['insn'])}; the remaining {fmt_int(pr['insn'] - gp['insn'])} are the "
                 "checks, the mean propagation, the rotation matrix and the covariance bound pass. Of "
                 f"a ToF update's {fmt_int(tf['insn'])}, the model takes {fmt_int(gm['insn'])}; the "
                 f"remaining {fmt_int(tf['insn'] - gm['insn'])} are the checks, the scalar Joseph "
                 "update and its bounds. The reset (`mekf_finalize`, once after a tick's updates) "
                 f"spends {fmt_int(gr['insn'])} in the generated `G P Gᵀ`, the rest in the "
                 "quaternion product and normalisation, the rotation matrix and the bounds.\n")
    o.append("### Goals\n")
    o.append("| goal | measured | verdict | measured / limit |")
    o.append("|---|---|---|---|")
    for g in goals(res):
        o.append("| " + " | ".join(g) + " |")
    o.append("")
    o.append("### Instruction mix per call (instructions by class)\n")
    classes = MIX_CLASSES
    o.append("| component | " + " | ".join(classes) + " |")
    o.append("|---|" + "---:|" * len(classes))
    for name, r in res.items():
        if name == "overhead":
            continue
        o.append(f"| `{name}` | " + " | ".join(fmt_int(r["mix"].get(c, 0.0)) for c in classes) + " |")
    o.append("")
    o.append("### Cycle model (Cortex-M4 TRM, ARM DDI 0439B)\n")
    o.append(CYCLE_MODEL)
    o.append("Flash: 5 wait states at 168 MHz (RM0090 §3.5.1, table 10); the ART accelerator "
             "(128-bit prefetch, 64-line instruction cache, 8-line data cache) hides them for "
             "straight code and cached loops, which the estimate assumes; the *bound* column "
             "charges them on every taken branch. Literal-pool loads from flash are priced as "
             "ordinary loads. On a board the firmware reads `DWT_CYCCNT` instead (enabled at "
             "start through DEMCR.TRCENA and DWT_CTRL.CYCCNTENA, used when it advances) and "
             "prints measured cycles per component (`cycles=`); QEMU's DWT reads 0.\n")
    o.append("### Target machine and tools\n")
    o.append("```\n" + machine.strip() + "\n```\n")
    return "\n".join(o)


# Host goals on criterion's fastest sample: (label, benchmark, peer or None,
# limit, kind). kind "ratio": fastest / peer's fastest ≤ limit; "ns": fastest ≤ limit;
# "rate": 1e3 / fastest (M per second) ≥ limit.
HOST_GOALS = [
    ("linalg 9×9 matmul ≤ 1.0× nalgebra", "matmul_9x9/linalg", "matmul_9x9/nalgebra", 1.0, "ratio"),
    ("linalg 9×9 Cholesky factor + solve ≤ 1.0× nalgebra", "cholesky_solve_9x9/linalg",
     "cholesky_solve_9x9/nalgebra", 1.0, "ratio"),
    ("MEKF predict ≤ 300 ns", "estimators_mekf_f32/predict", None, 300.0, "ns"),
    ("MEKF scalar update (ToF: 1 scalar + reset) ≤ 100 ns",
     "estimators_mekf_f32/update_tof (1 scalar + reset)", None, 100.0, "ns"),
    ("MEKF scalar update (yaw: 1 scalar + reset) ≤ 100 ns",
     "estimators_mekf_f32/update_yaw (1 scalar + reset)", None, 100.0, "ns"),
    ("Lee step (full feed-forward) + mixer ≤ 100 ns", "control/lee_step+power_full", None, 100.0, "ns"),
    ("Lee step (firmware-compatible) + mixer ≤ 100 ns", "control/lee_step+power_firmware_compat", None,
     100.0, "ns"),
    ("RK4 ≥ 10 M steps/s (f32, logging parameters)", "sim_step_3d_f32/logging_rk4", None, 10.0, "rate"),
    ("RK4 ≥ 10 M steps/s (f64, logging parameters)", "sim_step_3d_f64/logging_rk4", None, 10.0, "rate"),
    ("RK4 ≥ 10 M steps/s (f32, every model term)", "sim_step_3d_f32/full_rk4", None, 10.0, "rate"),
    ("RK4 ≥ 10 M steps/s (f64, every model term)", "sim_step_3d_f64/full_rk4", None, 10.0, "rate"),
]


def fastest_sample(dirpath: str):
    """Fastest criterion sample (ns per iteration) from new/sample.json, or None."""
    try:
        with open(os.path.join(dirpath, "sample.json")) as f:
            smp = json.load(f)
        return min(t / i for t, i in zip(smp["times"], smp["iters"]) if i > 0)
    except (OSError, ValueError, KeyError):
        return None


def host_goals_markdown(rows) -> list[str]:
    fast = {b: fs for b, _, _, fs in rows if fs is not None}
    o = ["Goals on the fastest sample (the machine is shared, so medians are not comparable; "
         "the fastest sample is the least disturbed one):\n",
         "| goal | benchmark | fastest | peer fastest | measured | verdict |",
         "|---|---|---:|---:|---:|---|"]
    for label, b, peer, limit, kind in HOST_GOALS:
        if b not in fast or (peer and peer not in fast):
            continue
        v = fast[b]
        if kind == "ratio":
            r = v / fast[peer]
            o.append(f"| {label} | `{b}` | {v:,.1f} ns | {fast[peer]:,.1f} ns | {r:.2f}× | "
                     f"{'met' if r <= limit else '**missed**'} |")
        elif kind == "ns":
            o.append(f"| {label} | `{b}` | {v:,.1f} ns | — | {v:,.1f} ns | "
                     f"{'met' if v <= limit else '**missed**'} |")
        else:
            rate = 1e3 / v
            o.append(f"| {label} | `{b}` | {v:,.1f} ns | — | {rate:.1f} M/s | "
                     f"{'met' if rate >= limit else '**missed**'} |")
    o.append("")
    return o


def criterion_markdown(root: str) -> str:
    rows = []
    for dirpath, _, files in os.walk(root):
        if "estimates.json" in files and os.path.basename(dirpath) == "new":
            bench = os.path.relpath(os.path.dirname(dirpath), root)
            if bench.startswith("report") or "/report" in bench:
                continue
            with open(os.path.join(dirpath, "estimates.json")) as f:
                est = json.load(f)
            rows.append((bench, est["median"]["point_estimate"], est["mean"]["point_estimate"],
                         fastest_sample(dirpath)))
    rows.sort()
    newest = max((os.path.getmtime(os.path.join(dp, "estimates.json"))
                  for dp, _, fs in os.walk(root) if "estimates.json" in fs), default=0)
    import time
    when = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(newest)) if newest else "?"
    load = os.environ.get("RFR_BENCH_LOAD", "")
    o = ["## Host: every criterion benchmark (one `cargo bench -p benches` run)\n",
         f"Run finished {when}, "
         + ("with `QUICK=1` (`--warm-up-time 1 --measurement-time 2`)" if os.environ.get("QUICK") == "1"
            else "with criterion's default warm-up and measurement times")
         + (f"; {load}" if load else "") + ".\n",
         "Regenerated by `bash scripts/bench-report.sh` (criterion's `new/estimates.json` and "
         "`new/sample.json` of each benchmark; median, mean and fastest sample in ns per "
         "iteration; the machine is shared, so compare rows of one run only). The per-crate "
         "sections above explain the peers.\n"]
    o.extend(host_goals_markdown(rows))
    o += ["| benchmark | median ns | mean ns | fastest sample ns |", "|---|---:|---:|---:|"]
    for b, med, mean, fs in rows:
        o.append(f"| `{b}` | {med:,.1f} | {mean:,.1f} | {'—' if fs is None else f'{fs:,.1f}'} |")
    o.append("")
    return "\n".join(o)


def replace_between(text: str, begin: str, end: str, body: str, insert_before: str | None) -> str:
    block = f"{begin}\n{body}\n{end}"
    if begin in text and end in text:
        a = text.index(begin)
        b = text.index(end) + len(end)
        return text[:a] + block + text[b:]
    if insert_before and insert_before in text:
        i = text.index(insert_before)
        return text[:i] + block + "\n\n" + text[i:]
    return text.rstrip("\n") + "\n\n" + block + "\n"


def load(dirpath: str):
    insns = parse_objdump(os.path.join(dirpath, "objdump.txt"))
    sizes = parse_nm(os.path.join(dirpath, "nm.txt"))
    run = parse_run(os.path.join(dirpath, "stdout.1"), os.path.join(dirpath, "counts.1"))
    return analyse(run, insns, sizes)


def repeatability(dirpath: str) -> tuple[bool, str]:
    a, b = os.path.join(dirpath, "counts.1"), os.path.join(dirpath, "counts.2")
    if not os.path.exists(b):
        return True, "one run only (second run skipped)."
    same = open(a, "rb").read() == open(b, "rb").read()
    so = open(os.path.join(dirpath, "stdout.1")).read() == open(os.path.join(dirpath, "stdout.2")).read()
    n = sum(1 for line in open(a) if line.startswith("r "))
    if same and so:
        return True, (f"two runs in this report gave byte-identical plugin output ({n} regions, every "
                      "per-address count) and identical firmware output.")
    return False, "the two runs DIFFER (plugin output identical: %s, firmware output identical: %s)." % (same, so)


def check(dirpath: str) -> int:
    run = parse_run(os.path.join(dirpath, "stdout.1"), os.path.join(dirpath, "counts.1"))
    names = [c[0] for c in run]
    bad = 0
    machine = open(os.path.join(dirpath, "machine.txt")).read()
    required = (REQUIRED + ([] if "OSQP C: not built" in machine else [OSQP])
                + ([] if "firmware C: not built" in machine else FIRMWARE_C))
    for n in required:
        if n not in names:
            print(f"bench-target: component {n} missing")
            bad += 1
    for n, fields, regions, counts in run:
        if int(fields.get("calls", -1)) != len(regions) or not regions or min(regions) <= 0:
            print(f"bench-target: {n}: {fields.get('calls')} calls but {len(regions)} counted regions")
            bad += 1
    ok, msg = repeatability(dirpath)
    print("bench-target: repeatability:", msg)
    if not ok:
        bad += 1
    res = load(dirpath)
    # Known sequences: exact counts and the cycle model's prices.
    for n, want_i, want_c in (("calibration/nop100", 100, 100), ("calibration/vdiv10", 10, 140)):
        r = res.get(n)
        if r is None or r["insn"] != want_i or r["min"] != r["max"] or abs(r["cycles"] - want_c) > 1e-9:
            got = "missing" if r is None else f"{r['insn']} instructions, {r['cycles']} cycles est."
            print(f"bench-target: {n}: want {want_i} instructions and {want_c} cycles est., got {got}")
            bad += 1
    # Instruction-count goals met when they were set: a regression fails the check.
    for g in goals(res):
        if any(g[0].startswith(k) for k in GATED):
            print(f"bench-target: goal {g[0]}: {g[1]} ({g[2]}, {g[3]})")
            if g[2] != "met":
                bad += 1
    for n, r in res.items():
        print(f"  {n:40s} {r['calls']:5d} calls {r['insn']:12,.0f} instr/call {r['cycles']:12,.0f} cycles est.")
    if bad:
        print(f"bench-target: {bad} problem(s)")
        return 1
    print(f"bench-target: ok, {len(res)} components counted")
    return 0


def main(argv: list[str]) -> int:
    if len(argv) < 3 or argv[1] not in ("check", "table", "write"):
        print(__doc__, file=sys.stderr)
        return 2
    mode, d = argv[1], argv[2]
    if mode == "check":
        return check(d)
    res = load(d)
    ok, rep = repeatability(d)
    machine = open(os.path.join(d, "machine.txt")).read()
    md = target_markdown(res, machine, rep, memory_note(parse_nm_all(os.path.join(d, "nm.txt")), res))
    if mode == "table":
        print(md)
        return 0 if ok else 1
    path = argv[3]
    crit = None
    if "--criterion" in argv:
        crit = argv[argv.index("--criterion") + 1]
    text = open(path).read()
    text = replace_between(text, "<!-- bench-target:begin -->", "<!-- bench-target:end -->", md, "\n## ")
    if crit:
        text = replace_between(text, "<!-- bench-host-all:begin -->", "<!-- bench-host-all:end -->",
                               criterion_markdown(crit), None)
    with open(path, "w") as f:
        f.write(text)
    print(f"bench_report: wrote {path}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
