#!/usr/bin/env bash
# The course book (book/): build it into book/build and check it.
#
#   bash scripts/book.sh              # build + every check (what scripts/test.sh's `book` step runs)
#   bash scripts/book.sh --install    # only install the pinned mdbook into .tools/ (test.sh's setup)
#   bash scripts/book.sh --no-checks  # build pages and figures only (then open book/build/index.html)
#
# Steps: the figures (SVG) and the text outputs the pages show are made by rfr's commands
# into book/gen (git-ignored, remade every time; a page whose figure was not made has a
# broken link, which the link check fails) — those that need the real logs only with
# RFR_DATA set, else a placeholder that says so; every {{#include}} resolves to an
# existing file and anchor (scripts/book_check.py); mdbook builds the pages (any warning
# fails) and the figures are copied to book/build/figures; every relative link, figure
# and #anchor in the HTML resolves; every exercise check passes against rfr's reference
# solutions and fails against the empty stubs (the sympy one with the codegen venv).
# Offline once mdbook is installed.
set -euo pipefail

# The one pin of mdbook (registry crate; no serve/watch features: the book is opened
# from disk, and they would add a web server's dependencies to the install).
MDBOOK_VERSION=0.5.4

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
TOOLS="$root/.tools"
MDBOOK="${MDBOOK:-$TOOLS/bin/mdbook}"

install_mdbook() {
    if [ -x "$MDBOOK" ] && [ "$("$MDBOOK" --version)" = "mdbook v$MDBOOK_VERSION" ]; then
        echo "mdbook $MDBOOK_VERSION present ($MDBOOK)"
        return 0
    fi
    echo "installing mdbook $MDBOOK_VERSION into $TOOLS (a few minutes on two cores)"
    cargo install mdbook --version "$MDBOOK_VERSION" --locked --no-default-features \
        --features search --root "$TOOLS"
}

case "${1:-}" in
--install)
    install_mdbook
    exit 0
    ;;
--no-checks | "") ;;
*)
    echo "book.sh: unknown argument '$1' (--install, --no-checks)" >&2
    exit 2
    ;;
esac
checks=1
[ "${1:-}" = --no-checks ] && checks=0

[ -x "$MDBOOK" ] || { echo "book.sh: no mdbook at $MDBOOK — run: bash scripts/book.sh --install" >&2; exit 1; }
PY=python3
OUT="$root/book/build"
# Made by rfr's commands on every build (git-ignored): the SVGs, copied into
# $OUT/figures after mdbook has built the pages, and the text outputs the pages include.
GEN="$root/book/gen"
FIG="$GEN/figures"
target_dir="${CARGO_TARGET_DIR:-$root/target}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

echo "-- figures (rfr commands)"
# The dev profile: the same artefacts as the test step's, so CI compiles rfr once.
cargo build -q -p rfr
rfr="$target_dir/debug/rfr"
rm -rf "$GEN"
mkdir -p "$FIG"
svg() { $PY scripts/book_check.py svg "$@"; }

"$rfr" fly -o "$tmp/fly" >"$tmp/fly.txt"
grep -v "^wrote " "$tmp/fly.txt" >"$GEN/fly-summary.txt"
svg "$tmp/fly/report.html" "$FIG" fly- position_x position_z attitude_roll errors motors path3d
"$rfr" fly --estimator truth --scenario step -o "$tmp/step" >/dev/null
svg "$tmp/step/report.html" "$FIG" step- position_x attitude_pitch motors
"$rfr" fly --scenario gates --estimator truth -o "$tmp/gates" >/dev/null
svg "$tmp/gates/report.html" "$FIG" gates- path3d motors
"$rfr" plan examples/gate.toml -o "$tmp/plan" >/dev/null
svg "$tmp/plan/report.html" "$FIG" plan- position velocity acceleration tilt
cargo run -q -p sim --example integrator_table --features std -- "$tmp/int" >/dev/null
cp "$tmp/int/integrators.svg" "$FIG/integrators.svg"

# Figures of the real logs: made when RFR_DATA is set, else a placeholder that says so.
data="${RFR_DATA:-}"
case "$data" in "" | /*) ;; *) data="$root/$data" ;; esac
need_data() { # need_data <out.svg> <what>
    $PY scripts/book_check.py placeholder "$FIG/$1" "$2 — set RFR_DATA and rebuild (bash scripts/book.sh)"
}
if [ -n "$data" ]; then
    "$rfr" replay "$data/crazyflie/mekf/fr00" -o "$tmp/fr00" | grep -v "^wrote " >"$GEN/fr00-summary.txt"
    svg "$tmp/fr00/report.html" "$FIG" fr00- position_x position_z attitude_roll position_error
    "$rfr" replay "$data/crazyflie/flights/jana00" --estimator madgwick -o "$tmp/jana00" | grep -v "^wrote " >"$GEN/jana00-summary.txt"
    svg "$tmp/jana00/report.html" "$FIG" jana00- attitude_roll attitude_error
    "$rfr" validate "$data/crazyflie/flights" -o "$tmp/val" >/dev/null
    cp "$tmp/val/validation-kstep.svg" "$FIG/validation-kstep.svg"
else
    for f in fr00-position_x fr00-position_z fr00-attitude_roll fr00-position_error; do
        need_data "$f.svg" "rfr replay \$RFR_DATA/crazyflie/mekf/fr00"
    done
    for f in jana00-attitude_roll jana00-attitude_error; do
        need_data "$f.svg" "rfr replay \$RFR_DATA/crazyflie/flights/jana00 --estimator madgwick"
    done
    need_data validation-kstep.svg "rfr validate \$RFR_DATA/crazyflie/flights"
    for f in fr00 jana00; do
        echo "(needs the real logs: set RFR_DATA and rebuild the book)" >"$GEN/$f-summary.txt"
    done
    echo "RFR_DATA unset: the $(ls "$FIG" | grep -c '^\(fr00\|jana00\|validation\)') real-log figures are placeholders"
fi
echo "book: $(find "$FIG" -name '*.svg' | wc -l) figures in $FIG"

echo "-- includes"
$PY scripts/book_check.py includes book/src

echo "-- mdbook build"
# mdbook empties the build folder first, so no figure of an earlier build survives.
"$MDBOOK" build book 2>&1 | tee "$tmp/mdbook.log"
if grep -Eq '\b(WARN|ERROR)\b' "$tmp/mdbook.log"; then
    echo "book.sh: mdbook warned (above); the book must build cleanly" >&2
    exit 1
fi
cp -r "$FIG" "$OUT/figures"

[ "$checks" = 1 ] || { echo "book: built $OUT/index.html (checks skipped)"; exit 0; }

echo "-- links"
$PY scripts/book_check.py links "$OUT"

echo "-- exercises against the reference solutions (must pass)"
cargo test -p rfr-exercises --features reference 2>&1 | tee "$tmp/reference.log"
[ "${PIPESTATUS[0]}" -eq 0 ] || { echo "book.sh: an exercise check fails on the reference solutions" >&2; exit 1; }

echo "-- exercises against the empty stubs (every check must fail)"
set +e
cargo test -p rfr-exercises --no-fail-fast >"$tmp/stubs.log" 2>&1
rc=$?
set -e
if [ "$rc" -eq 0 ]; then
    echo "book.sh: the exercise checks passed against the empty stubs" >&2
    exit 1
fi
$PY scripts/book_check.py stubs "$tmp/reference.log" "$tmp/stubs.log"

echo "-- sympy exercise (project venv): reference must pass, stub must fail"
venv_py="$root/.venv/bin/python"
[ -x "$venv_py" ] || { echo "book.sh: no $venv_py — run scripts/test.sh's setup (the codegen venv)" >&2; exit 1; }
"$venv_py" book/exercises/py/check_flow_jacobian.py --reference
set +e
"$venv_py" book/exercises/py/check_flow_jacobian.py >"$tmp/py-stub.log" 2>&1
rc=$?
set -e
if [ "$rc" -ne 1 ] || ! grep -q '^check failed: ' "$tmp/py-stub.log"; then
    cat "$tmp/py-stub.log" >&2
    echo "book.sh: the sympy exercise's check did not fail cleanly against its stub (exit $rc)" >&2
    exit 1
fi
echo "book: the sympy exercise's check fails against its stub, as it must"
echo "book: built and checked $OUT/index.html"
