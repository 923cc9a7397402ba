#!/usr/bin/env python3
"""Static stack bound per entry point, from `arm-none-eabi-objdump -d` of a linked
program (the C test program or the real cf2.elf): each function's frame (push/stmdb/
vpush of registers plus `sub sp, #N`) and its direct calls (bl, b.w and b to a symbol),
then the deepest path through the call graph.

Indirect calls (`blx rN`) are not followed: the caller of a function-pointer entry point
is accounted for with a chain (`fw_check.py`, `frames_of_chain`). Recursion: a call back
into a function already on the path is cut (its frames counted once); rfr's ABI paths
have none, the firmware's fault paths (assertFail ↔ the LED/syslink code) do.
`--without SUBSTRING` drops matching functions from the graph, to show a bound under an
argued-unreachable callee; `--stop NAME` keeps the exact function NAME but not its
callees (e.g. the firmware's `assertFail`, which resets the MCU).

    arm-none-eabi-objdump -d --no-show-raw-insn c-test.elf > c-test.dis
    python3 stack_bound.py c-test.dis rfr_controller_step [--without rem_pio2_large]
"""
import re
import sys


def parse(path):
    """`(frames, calls, indirect)`: frame bytes per function, the set of direct callees,
    and how the function makes an indirect call: "call" (`blx reg`), "tail" (`bx reg`
    after releasing its frame, a tail call through a function pointer) or False."""
    frames, calls, indirect, fn = {}, {}, {}, None
    for line in open(path):
        m = re.match(r"^[0-9a-f]+ <(.+)>:", line)
        if m:
            fn = m.group(1)
            frames[fn], calls[fn], indirect[fn] = 0, set(), False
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
        if re.search(r"\tblx\s+(r\d+|ip)$", line.rstrip()):
            indirect[fn] = "call"
        elif re.search(r"\tbx\s+(r\d+|ip)$", line.rstrip()) and not indirect[fn]:
            indirect[fn] = "tail"
    return frames, calls, indirect


class Graph:
    """The call graph of one disassembly, with the deepest-path search."""

    def __init__(self, path, without=(), stop=()):
        self.frames, self.calls, self.indirect = parse(path)
        self.skip = {f for f in self.frames if any(w in f for w in without)}
        self.stop = set(stop)
        self.memo = {}

    def peak(self, root):
        """`(bytes, path)` of the deepest path from `root`; path = [(function, frame)]."""
        sys.setrecursionlimit(100000)
        return self._peak(root, [], set())[:2]

    def _peak(self, f, path, on_path):
        # Returns (total, path, cut): `cut` is the shallowest depth of a function on the
        # current path that a cycle below `f` returned to. A result without a cut into
        # the path above `f` does not depend on that path and is memoised.
        if f in self.memo:
            return self.memo[f]
        depth = len(path)
        best, best_path, cut = 0, (), depth + 1
        if f not in self.stop:
            path.append(f)
            on_path.add(f)
            for c in sorted(self.calls.get(f, ())):
                if c in self.skip:
                    continue
                if c in on_path:
                    cut = min(cut, path.index(c))
                    continue
                t, p, k = self._peak(c, path, on_path)
                cut = min(cut, k)
                if t > best:
                    best, best_path = t, p
            path.pop()
            on_path.discard(f)
        res = (self.frames.get(f, 0) + best, ((f, self.frames.get(f, 0)),) + best_path, cut)
        if cut >= depth:
            self.memo[f] = (res[0], res[1], depth + 1)
        return res

    def chain_frames(self, chain):
        """Frames of the callers above an entry point: `chain` = [caller, ..., last
        caller], each calling the next directly, the last through a function pointer
        (its frame counts 0 when that is a tail call: released before the jump).
        Raises ValueError when a link is not there (a changed or inlined firmware)."""
        for a, b in zip(chain, chain[1:]):
            if a not in self.frames:
                raise ValueError(f"{a}: not in the disassembly")
            if b not in self.calls[a]:
                raise ValueError(f"{a} does not call {b} directly")
        last = chain[-1]
        if last not in self.frames:
            raise ValueError(f"{last}: not in the disassembly")
        if not self.indirect[last]:
            raise ValueError(f"{last} makes no indirect call")
        out = [(f, self.frames[f]) for f in chain]
        if self.indirect[last] == "tail":
            out[-1] = (last, 0)
        return out


def main():
    args = sys.argv[1:]
    without, stop = [], []
    for opt, dest in (("--without", without), ("--stop", stop)):
        while opt in args:
            i = args.index(opt)
            dest.append(args[i + 1])
            del args[i : i + 2]
    g = Graph(args[0], without, stop)
    for root in args[1:]:
        total, path = g.peak(root)
        print(f"{root}: static bound {total} B" + (f" (without {', '.join(without)})" if without else ""))
        for f, b in path:
            print(f"    {b:5d} {f[:100]}")


if __name__ == "__main__":
    main()
