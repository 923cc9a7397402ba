"""Entry point: ``python -m rfr_codegen [--check] [--only NAME] [--out DIR] [--backends]``.

* no option: write every generated file into the repository;
* ``--check``: regenerate in memory; fail if a committed file differs (fixtures: beyond
  their tolerance) or if a generator's folder holds a file that no generator writes;
* ``--out DIR``: write into DIR (same relative paths) instead of the repository;
* ``--backends``: run the generators in subprocesses under several numerical back-end
  configurations (OpenBLAS core types, numpy's SIMD dispatch disabled) and fail unless
  every configuration writes byte-identical solver files (the committed ones, with
  ``--check``).
"""

from __future__ import annotations

import argparse
import difflib
import filecmp
import importlib
import os
import pathlib
import subprocess
import sys
import tempfile

from . import Fixture

# Generator modules, in order. Each has generate() -> {relative path: text | Fixture}.
GENERATORS = [
    "rfr_codegen.mekf",
    "rfr_codegen.qp",
]

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _dispatched_numpy_features() -> str:
    """numpy's run-time dispatched SIMD targets on this machine (those it may disable)."""
    import numpy as np  # noqa: PLC0415

    core = getattr(np, "_core", None) or np.core
    found = core._multiarray_umath.__cpu_dispatch__
    return ",".join(found)


def backend_configs() -> list[dict[str, str]]:
    """Numerical back-end settings standing in for other CPUs: OpenBLAS's kernels for old
    cores (no AVX/FMA), numpy without its dispatched SIMD paths, and both."""
    npy = _dispatched_numpy_features()
    cfgs = [
        {},
        {"OPENBLAS_CORETYPE": "Prescott"},
        {"OPENBLAS_CORETYPE": "Nehalem"},
        {"OPENBLAS_CORETYPE": "Haswell"},
    ]
    if npy:
        cfgs.append({"NPY_DISABLE_CPU_FEATURES": npy})
        cfgs.append({"OPENBLAS_CORETYPE": "Prescott", "NPY_DISABLE_CPU_FEATURES": npy})
    return cfgs


def run_backends(args) -> int:
    """Generate under each configuration into its own folder; compare the trees."""
    failed = False
    with tempfile.TemporaryDirectory() as tmp:
        outs = []
        for i, cfg in enumerate(backend_configs()):
            out = pathlib.Path(tmp) / f"cfg{i}"
            env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")}
            env.update(cfg)
            cmd = [sys.executable, "-m", "rfr_codegen", "--out", str(out), "--quiet"]
            if args.only:
                cmd += ["--only", args.only]
            label = " ".join(f"{k}={v}" for k, v in cfg.items()) or "default back-ends"
            r = subprocess.run(cmd, env=env, cwd=ROOT / "codegen", capture_output=True, text=True)
            if r.returncode != 0:
                print(f"FAIL  [{label}]: generator exited {r.returncode}\n{r.stdout}{r.stderr}")
                return 1
            outs.append((label, out))
        base_label, base = outs[0]
        files = sorted(p.relative_to(base) for p in base.rglob("*") if p.is_file())
        for label, out in outs[1:]:
            other = sorted(p.relative_to(out) for p in out.rglob("*") if p.is_file())
            if other != files:
                print(f"FAIL  [{label}]: writes other files than [{base_label}]")
                failed = True
                continue
            diff = [f for f in files if not filecmp.cmp(base / f, out / f, shallow=False)]
            solver = [f for f in diff if "/tests/fixtures/" not in f"/{f}"]
            if solver:
                failed = True
                print(f"FAIL  [{label}]: {len(solver)} solver files differ from [{base_label}]: "
                      + ", ".join(map(str, solver)))
            else:
                extra = f" (fixtures within tolerance differ: {', '.join(map(str, diff))})" if diff else ""
                print(f"ok    [{label}]: {len(files)} files byte-identical to [{base_label}]{extra}")
    if failed:
        print("generated solver data depends on the numerical back-end")
        return 1
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(prog="rfr_codegen", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="fail if committed output differs")
    ap.add_argument("--only", help="run one generator (module suffix, e.g. mekf)")
    ap.add_argument("--out", type=pathlib.Path, help="write into this folder instead of the repository")
    ap.add_argument("--backends", action="store_true",
                    help="require byte-identical output under several numerical back-ends")
    ap.add_argument("--quiet", action="store_true", help="print only failures")
    args = ap.parse_args()
    if args.backends:
        rc = run_backends(args)
        if rc or not args.check:
            return rc
    failed = False
    written: set[str] = set()
    owned: set[str] = set()
    say = (lambda *_: None) if args.quiet else print
    for name in GENERATORS:
        if args.only and not name.endswith("." + args.only):
            continue
        mod = importlib.import_module(name)
        files = mod.generate()
        owned.update(getattr(mod, "OWNED_DIRS", {str(pathlib.PurePosixPath(p).parent) for p in files}))
        for rel, item in sorted(files.items()):
            written.add(rel)
            text = item.text if isinstance(item, Fixture) else item
            if args.check:
                path = ROOT / rel
                old = path.read_text() if path.exists() else ""
                if isinstance(item, Fixture) and old:
                    why = item.differences(old)
                    if why:
                        failed = True
                        print(f"STALE {rel} (fixture): " + "; ".join(why))
                    else:
                        say(f"ok    {rel}" + ("" if old == text else " (fixture, within tolerance)"))
                elif old != text:
                    failed = True
                    print(f"STALE {rel}")
                    diff = difflib.unified_diff(
                        old.splitlines(), text.splitlines(), "committed", "regenerated", lineterm=""
                    )
                    for i, line in enumerate(diff):
                        if i > 40:
                            print("  ...")
                            break
                        print("  " + line)
                else:
                    say(f"ok    {rel}")
            else:
                path = (args.out or ROOT) / rel
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(text)
                say(f"wrote {rel}")
    if args.check:
        for d in sorted(owned):
            for p in sorted((ROOT / d).glob("*")):
                rel = str(p.relative_to(ROOT))
                if p.is_file() and rel not in written:
                    failed = True
                    print(f"ORPHAN {rel}: no generator writes it (delete it, or add its generator)")
    if failed:
        print("generated code is stale: run `python -m rfr_codegen` in codegen/ and commit")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
