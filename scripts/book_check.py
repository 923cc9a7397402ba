#!/usr/bin/env python3
"""Checks and figure helpers for the course book (book/, built by scripts/book.sh).

    book_check.py includes BOOK_SRC          every {{#include}} names a file and an anchor that exist
    book_check.py links BUILD_DIR            every relative href/src (and #fragment) in the HTML resolves
    book_check.py svg REPORT OUT PREFIX STEM...   the inline SVG plots of an rfr report.html, one file each
    book_check.py placeholder OUT TEXT       an SVG saying the figure needs the real logs (RFR_DATA)
    book_check.py stubs REF_LOG LOG          every test that passed in REF_LOG (`cargo test` on the
                                             reference solutions) fails in LOG (the stubs), no other

Standard library only, so it runs before the project's venv exists.
"""

from __future__ import annotations

import html
import html.parser
import os
import re
import sys
from pathlib import Path
from urllib.parse import unquote, urlsplit

INCLUDE = re.compile(r"(?<!\\)\{\{#(include|rustdoc_include)\s+([^}\s]+)\s*\}\}")


def fail(errors: list[str], what: str) -> int:
    for e in errors:
        print(f"book: {e}", file=sys.stderr)
    print(f"book: {len(errors)} broken {what}", file=sys.stderr)
    return 1


def check_includes(src: Path) -> int:
    """Includes by anchor only: a line range would drift silently when the code moves."""
    errors, count = [], 0
    for md in sorted(src.rglob("*.md")):
        text = md.read_text(encoding="utf-8")
        for m in INCLUDE.finditer(text):
            count += 1
            spec = m.group(2)
            path, _, anchor = spec.partition(":")
            where = f"{md.relative_to(src)}: {{{{#{m.group(1)} {spec}}}}}"
            target = (md.parent / path).resolve()
            if not target.is_file():
                errors.append(f"{where}: no file {path}")
                continue
            if not anchor:
                continue
            if re.fullmatch(r"[0-9:]+", anchor):
                errors.append(f"{where}: line ranges drift when the file changes; use an ANCHOR")
                continue
            lines = target.read_text(encoding="utf-8").splitlines()
            # The exact name: `foo` must not match `foo-bar` (\b stops at the hyphen).
            name = rf"\s*{re.escape(anchor)}(?![\w-])"
            starts = [i for i, l in enumerate(lines) if re.search(rf"\bANCHOR:{name}", l)]
            ends = [i for i, l in enumerate(lines) if re.search(rf"\bANCHOR_END:{name}", l)]
            if len(starts) != 1 or len(ends) != 1:
                errors.append(
                    f"{where}: anchor '{anchor}' has {len(starts)} ANCHOR and {len(ends)} ANCHOR_END lines in {path} (need one each)"
                )
                continue
            body = [l for l in lines[starts[0] + 1 : ends[0]] if "ANCHOR" not in l and l.strip()]
            if ends[0] < starts[0] or not body:
                errors.append(f"{where}: anchor '{anchor}' encloses nothing in {path}")
    if errors:
        return fail(errors, "includes")
    print(f"book: {count} includes resolve (every anchor found, none empty)")
    return 0


class _Collect(html.parser.HTMLParser):
    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.ids: set[str] = set()
        self.refs: list[tuple[str, str]] = []

    def handle_starttag(self, tag, attrs):
        for k, v in attrs:
            if v is None:
                continue
            if k in ("id", "name"):
                self.ids.add(v)
            if (k == "href" and tag in ("a", "link")) or (k == "src" and tag in ("img", "script", "iframe")):
                self.refs.append((tag, v))


def check_links(build: Path) -> int:
    pages: dict[Path, _Collect] = {}
    for f in sorted(build.rglob("*.html")):
        p = _Collect()
        p.feed(f.read_text(encoding="utf-8"))
        pages[f.resolve()] = p

    def ids_of(f: Path) -> set[str]:
        if f not in pages:
            p = _Collect()
            p.feed(f.read_text(encoding="utf-8"))
            pages[f] = p
        return pages[f].ids

    errors, count = [], 0
    for f, p in list(pages.items()):
        # mdbook's print page and 404 page repeat every chapter or use site-absolute links.
        if f.name in ("print.html", "404.html"):
            continue
        for tag, ref in p.refs:
            u = urlsplit(ref)
            if u.scheme or u.netloc or ref.startswith("//"):
                continue  # external: not checked (the book must build offline)
            count += 1
            target = f if not u.path else (f.parent / unquote(u.path)).resolve()
            if target.is_dir():
                target = target / "index.html"
            rel = f.relative_to(build.resolve())
            if not target.exists():
                errors.append(f"{rel}: <{tag}> {ref}: no such file")
                continue
            if u.fragment and target.suffix == ".html" and unquote(u.fragment) not in ids_of(target):
                errors.append(f"{rel}: <{tag}> {ref}: no id '{u.fragment}' in {target.name}")
    if errors:
        return fail(errors, "links")
    print(f"book: {count} relative links and figures in {len(pages)} pages resolve")
    return 0


def extract_svgs(report: Path, out: Path, prefix: str, stems: list[str]) -> int:
    text = report.read_text(encoding="utf-8")
    out.mkdir(parents=True, exist_ok=True)
    errors = []
    for stem in stems:
        m = re.search(
            rf'<figure id="{re.escape(html.escape(stem))}">.*?(<svg\b.*?</svg>)', text, re.S
        )
        if not m:
            errors.append(f"{report}: no plot '{stem}'")
            continue
        svg = m.group(1)
        if "xmlns=" not in svg[:300]:
            svg = svg.replace("<svg", '<svg xmlns="http://www.w3.org/2000/svg"', 1)
        (out / f"{prefix}{stem}.svg").write_text(svg + "\n", encoding="utf-8")
    if errors:
        return fail(errors, "figures")
    print(f"book: {len(stems)} figures from {report.name} → {out}/{prefix}*.svg")
    return 0


def placeholder(out: Path, text: str) -> int:
    out.parent.mkdir(parents=True, exist_ok=True)
    t = html.escape(text)
    out.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" width="640" height="120" viewBox="0 0 640 120">'
        '<rect x="1" y="1" width="638" height="118" fill="#fff8e0" stroke="#c90" stroke-dasharray="6 4"/>'
        '<text x="320" y="52" font-family="sans-serif" font-size="16" text-anchor="middle">'
        "This figure needs the real flight logs</text>"
        f'<text x="320" y="80" font-family="sans-serif" font-size="13" text-anchor="middle">{t}</text>'
        "</svg>\n",
        encoding="utf-8",
    )
    return 0


def test_results(log: Path) -> dict[tuple[str, str], str]:
    """(test binary, test name) → "ok" / "FAILED" / "ignored" from a `cargo test` log."""
    text = log.read_text(encoding="utf-8", errors="replace")
    out: dict[tuple[str, str], str] = {}
    binary = ""
    for line in text.splitlines():
        m = re.match(r"^\s*Running (.+?)(?: \(|$)", line)
        if m:
            binary = m.group(1)
            continue
        m = re.match(r"^test (\S+) \.\.\. (ok|FAILED|ignored)\b", line)
        if m:
            out[(binary, m.group(1))] = m.group(2)
    return out


def check_stubs(reference_log: Path, log: Path) -> int:
    """Exactly the checks that passed against the reference solutions must fail against
    the empty stubs: a check that passes on a stub checks nothing, and one that did not
    run (or pass) on the reference proves nothing by failing."""
    ref = test_results(reference_log)
    stub = test_results(log)
    passed_ref = {k for k, v in ref.items() if v == "ok"}
    failed_stub = {k for k, v in stub.items() if v == "FAILED"}
    errors = [f"exercise check '{b}: {t}' passes against the empty stub" for (b, t), v in sorted(stub.items()) if v == "ok"]
    errors += [f"exercise check '{b}: {t}' passed on the reference but does not fail on the stubs" for b, t in sorted(passed_ref - failed_stub)]
    errors += [f"exercise check '{b}: {t}' fails on the stubs but did not pass on the reference" for b, t in sorted(failed_stub - passed_ref)]
    if not passed_ref:
        errors.append("no exercise check passed on the reference run")
    if errors:
        return fail(errors, "checks")
    print(f"book: the {len(failed_stub)} exercise checks that pass on the reference fail against the empty stubs, as they must")
    return 0


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    cmd, args = argv[1], argv[2:]
    if cmd == "includes" and len(args) == 1:
        return check_includes(Path(args[0]))
    if cmd == "links" and len(args) == 1:
        return check_links(Path(args[0]))
    if cmd == "svg" and len(args) >= 4:
        return extract_svgs(Path(args[0]), Path(args[1]), args[2], args[3:])
    if cmd == "placeholder" and len(args) == 2:
        return placeholder(Path(args[0]), args[1])
    if cmd == "stubs" and len(args) == 2:
        return check_stubs(Path(args[0]), Path(args[1]))
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    os.environ.setdefault("PYTHONIOENCODING", "utf-8")
    sys.exit(main(sys.argv))
