#!/usr/bin/env bash
# Behaviour check for refactors: run every `experiment NAME --tiny` and a
# short `run --distance-m 2` with the given terralearn binary and compare
# their JSON, the run's map .npy layers, the markdown reports and the PNG
# figures byte for byte with a baseline.
#
#   tools/check_identical.sh record  BASELINE_DIR [BIN]   # before the change
#   tools/check_identical.sh compare BASELINE_DIR [BIN]   # after it
#
# BIN defaults to target/release/terralearn. Exit 0 only if every file of
# the baseline exists in the new outputs with identical bytes and the new
# outputs hold no compared file the baseline lacks.
set -euo pipefail
mode=${1:?record|compare}
base=${2:?baseline folder}
bin=${3:-${CARGO_TARGET_DIR:-target}/release/terralearn}
experiments=(vibration torque-clustering mech-testbed mech-beach visual-classifier novelty self-supervised learning-system)

produce() {
    local dest=$1
    rm -rf "$dest"
    mkdir -p "$dest"
    for e in "${experiments[@]}"; do
        "$bin" experiment "$e" --tiny --quiet --out "$dest/experiment/$e" >"$dest/$e.stdout" 2>"$dest/$e.stderr"
    done
    # The real-data experiment on the committed BorealTC excerpt.
    "$bin" experiment borealtc --tiny --quiet --data crates/terra_eval/tests/fixtures/borealtc-excerpt \
        --out "$dest/experiment/borealtc" >"$dest/borealtc.stdout" 2>"$dest/borealtc.stderr"
    "$bin" run --distance-m 2 --out "$dest/run" >"$dest/run.stdout" 2>"$dest/run.stderr"
}

# The compared files: every JSON, .npy, markdown and PNG file, sorted.
listing() { (cd "$1" && find experiment run -type f \( -name '*.json' -o -name '*.npy' -o -name '*.md' -o -name '*.png' \) | LC_ALL=C sort); }

case $mode in
record)
    produce "$base"
    listing "$base" >"$base/FILES"
    echo "recorded $(wc -l <"$base/FILES") files in $base"
    ;;
compare)
    new=$(mktemp -d)
    produce "$new"
    listing "$new" >"$new/FILES"
    status=0
    if ! diff -u "$base/FILES" "$new/FILES"; then
        echo "different file lists" >&2
        status=1
    fi
    same=0
    while read -r f; do
        if [[ -f "$new/$f" ]] && cmp -s "$base/$f" "$new/$f"; then
            same=$((same + 1))
        else
            echo "DIFFERENT: $f" >&2
            status=1
        fi
    done <"$base/FILES"
    echo "$same of $(wc -l <"$base/FILES") files byte-identical (new outputs in $new)"
    exit $status
    ;;
*)
    echo "usage: $0 record|compare BASELINE_DIR [BIN]" >&2
    exit 2
    ;;
esac
