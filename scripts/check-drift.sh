#!/usr/bin/env bash
# Every drift check of rfr's committed generated artefacts, in one command:
#
#   bash scripts/check-drift.sh                 # fail if any artefact is stale or orphaned
#   RFR_BLESS=1 bash scripts/check-drift.sh     # rewrite them all instead; review the diff
#   bash scripts/check-drift.sh golden orphans  # only the named parts (ids below)
#
# RFR_BLESS=1 is the one refresh switch: each generator below rewrites its artefact under
# it (the cargo tests read it themselves; codegen is run without --check).
#
#   codegen     estimators/src/generated/, planning/src/generated/, planning/tests/fixtures/
#               — python -m rfr_codegen (codegen/); --check also fails on a file in those
#               folders that it does not write, --backends on a byte that changes under
#               another numerical back-end
#   header      firmware/include/rfr.h — firmware/tests/header.rs (cbindgen)
#   recording   firmware/stm32f405/src/cases/firmware_figure8.rs — mission/tests/record_figure8.rs
#               (mission::recording)
#   golden      firmware/stm32f405/src/golden.rs — firmware/stm32f405/src/bless.rs (host f32
#               results of the on-target cases; after the recording, which is its input)
#   estimators  mission/tests/golden/*.csv — mission/tests/real_data.rs (the estimator replays; needs RFR_DATA;
#               without it the test skips, or fails when CI is set: testkit's policy)
#   orphans     committed files no generator writes: a golden CSV whose name no estimator
#               test names, a file in stm32f405/src/cases/ that cases/mod.rs does not declare
#
# Uses the venv of scripts/test.sh (.venv, from codegen/requirements.txt).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

PARTS="codegen header recording golden estimators orphans"
want=("$@")
[ "${#want[@]}" -gt 0 ] || read -r -a want <<<"$PARTS"
for p in "${want[@]}"; do
    [[ " $PARTS " == *" $p "* ]] || { echo "check-drift: unknown part '$p' (parts: $PARTS)" >&2; exit 2; }
done
on() { [[ " ${want[*]} " == *" $1 "* ]]; }
bless="${RFR_BLESS:-0}"
export RFR_BLESS="$bless"
mode=check
[ "$bless" = 1 ] && mode=refresh
host="$(rustc -vV | sed -n 's/^host: //p')"
fail=0
part() { echo "---- check-drift: $1 ($mode)"; }

if on codegen; then
    part codegen
    py="$root/.venv/bin/python"
    [ -x "$py" ] || { echo "check-drift: $py missing (bash scripts/test.sh sets up .venv)" >&2; exit 1; }
    if [ "$bless" = 1 ]; then
        (cd codegen && "$py" -m rfr_codegen)
    else
        (cd codegen && "$py" -m rfr_codegen --check --backends)
    fi
fi
if on header; then
    part header
    cargo test -q -p firmware --test header
fi
if on recording; then
    part recording
    cargo test -q -p mission --test record_figure8
fi
if on golden; then
    part golden
    (cd firmware/stm32f405 && cargo test -q --lib --target "$host")
fi
if on estimators; then
    part estimators
    cargo test -q -p mission --test real_data
fi
if on orphans; then
    part orphans
    for f in mission/tests/golden/*; do
        stem="$(basename "$f" .csv)"
        if ! grep -q "\"$stem\(\.csv\)\?\"" mission/tests/*.rs mission/tests/common/*.rs; then
            echo "check-drift: orphan $f (no estimator test names \"$stem\")" >&2
            fail=1
        fi
    done
    for f in firmware/stm32f405/src/cases/*.rs; do
        m="$(basename "$f" .rs)"
        [ "$m" = mod ] && continue
        if ! grep -q "^pub mod $m;" firmware/stm32f405/src/cases/mod.rs; then
            echo "check-drift: orphan $f (not declared in cases/mod.rs)" >&2
            fail=1
        fi
    done
fi
[ "$fail" = 0 ] || exit 1
if [ "$bless" = 1 ]; then
    echo "check-drift: refreshed ${want[*]}; review with git diff, then run again without RFR_BLESS"
else
    echo "check-drift: ${want[*]}: current"
fi
