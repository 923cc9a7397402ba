#!/usr/bin/env python3
"""Static stack bound per entry point, from `arm-none-eabi-objdump -d` of the C test
program: each function's frame (push/stmdb/vpush of registers plus `sub sp, #N`) and its
direct calls (bl, b.w and b to a symbol), then the deepest path through the call graph.
Indirect calls and recursion are not followed (rfr has neither on the ABI paths; the
recursion guard cuts cycles). `--without SUBSTRING` drops matching functions from the
graph, to show a bound under an argued-unreachable callee.

    arm-none-eabi-objdump -d --no-show-raw-insn c-test.elf > c-test.dis
    python3 stack_bound.py c-test.dis rfr_controller_step [--without rem_pio2_large]
"""
import functools
import re
import sys


def parse(path):
    frames, calls, fn = {}, {}, None
    for line in open(path):
        m = re.match(r"^[0-9a-f]+ <(.+)>:", line)
        if m:
            fn = m.group(1)
            frames[fn], calls[fn] = 0, set()
            continue
        if fn is None:
            continue
        m = re.search(r"\t(push|stmdb|vpush|sub|subw)(\.w)?\s+(.*)", line)
        if m:
            op, args = m.group(1), m.group(3)
            if op in ("push", "stmdb", "vpush"):
                if op == "stmdb" and not args.startswith("sp!"):
                    continue
                n = 0
                for r in re.search(r"\{(.*)\}", args).group(1).split(","):
                    r = r.strip()
                    rng = re.match(r"([rsd])(\d+)-[rsd](\d+)", r)
                    width = 8 if r.startswith("d") else 4
                    n += (int(rng.group(3)) - int(rng.group(2)) + 1) * width if rng else width
                frames[fn] += n
            elif args.startswith(("sp, sp, #", "sp, #")):
                frames[fn] += int(re.search(r"#(\d+)", args).group(1))
        m = re.search(r"\t(bl|b\.w|b)\s+[0-9a-f]+ <([^>+]+)>", line)
        if m and m.group(2) != fn:
            calls[fn].add(m.group(2))
    return frames, calls


def main():
    args = sys.argv[1:]
    without = []
    while "--without" in args:
        i = args.index("--without")
        without.append(args[i + 1])
        del args[i : i + 2]
    frames, calls = parse(args[0])
    sys.setrecursionlimit(100000)
    skip = {f for f in frames if any(w in f for w in without)}

    @functools.lru_cache(None)
    def peak(f, depth=0):
        best = (0, ())
        if depth < 200:
            for c in calls.get(f, ()):
                if c not in skip:
                    p = peak(c, depth + 1)
                    if p[0] > best[0]:
                        best = p
        return frames.get(f, 0) + best[0], ((f, frames.get(f, 0)),) + best[1]

    for root in args[1:]:
        total, path = peak(root)
        print(f"{root}: static bound {total} B" + (f" (without {', '.join(without)})" if without else ""))
        for f, b in path:
            print(f"    {b:5d} {f[:100]}")


if __name__ == "__main__":
    main()
