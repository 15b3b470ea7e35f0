#!/usr/bin/env bash
# Peak memory and wall time of long traverses (issue 16, docs/long-traverses.md):
# `terralearn simulate --no-cameras` and `terralearn run` (cameras on, map
# images only at the thesis moments and the end) on mars with its path
# follower on (drive.path_lookahead_m = 2, so the rover stays on the 3 m
# terrain strip), for each distance given (default 10 100 1000 m).
#
#   tools/long_traverse.sh [BIN] [DISTANCES...]
#
# BIN defaults to target/release/terralearn. Needs GNU time (/usr/bin/time)
# and about 4 GB of disk per km (the 44.1 kHz WAV). Prints a markdown table.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/terralearn}
shift || true
distances=("$@")
[ ${#distances[@]} -gt 0 ] || distances=(10 100 1000)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed 's/^behavior = "incremental_slip"$/behavior = "incremental_slip"\npath_lookahead_m = 2.0/' \
    crates/terra_sim/scenarios/mars.toml >"$work/mars-follow.toml"
grep -q '^path_lookahead_m = 2.0' "$work/mars-follow.toml"

measure() { # label, command...: one table row from GNU time
    local label=$1
    shift
    /usr/bin/time -f "%e %U %M" -o "$work/time" "$@" >"$work/stdout" 2>"$work/stderr"
    read -r wall user rss <"$work/time"
    printf '| %s | %.0f | %.0f | %.0f |\n' "$label" "$wall" "$user" "$((rss / 1024))"
}

echo "| command | wall s | CPU user s | peak RSS MB |"
echo "|---|---|---|---|"
for d in "${distances[@]}"; do
    measure "simulate --no-cameras, $d m" "$bin" simulate --scenario "$work/mars-follow.toml" \
        --distance-m "$d" --no-cameras --quiet --out "$work/log"
    rm -rf "$work/log"
    measure "run, $d m" "$bin" run --scenario "$work/mars-follow.toml" --distance-m "$d" \
        --every 0 --quiet --out "$work/run"
    grep -E "^(wall time|frames|map)" "$work/stdout" | sed 's/^/    /' >&2 || true
    rm -rf "$work/run"
done
