#!/bin/sh
# The docs' match table, regenerated from eval's JSON output (issue 16: figures that cannot
# go stale). Runs every evaluation below, writes each JSON object under target/figures/, then
# replaces the block between `<!-- figures:begin -->` and `<!-- figures:end -->` in each file
# given (default: docs/stacking.md), stamped with the date and the machine.
#
#   stacking-example/figures.sh [RUNS] [FILE.md ...]     (RUNS: matches per row, default 100)
#
# Run from the repository's root. About 4 s of one core per full match: 100 runs x 8 rows
# take some 28 minutes on two cores.
set -eu
runs=${1:-100}
[ $# -gt 0 ] && shift
files=${*:-docs/stacking.md}
out=${CARGO_TARGET_DIR:-target}/figures
mkdir -p "$out"
cargo build --release -q -p reach-stacking
rows=""
row() {
    name=$1; key=$2; shift 2
    cargo run --release -q -p reach-stacking -- eval --runs "$runs" "$@" --json > "$out/$key.json"
    rows="$rows${rows:+
}$name|eval --runs $runs${*:+ $*}|$out/$key.json"
}
row "default scene" default
row "real camera (noise, z bias, dropouts, viewpoint bias, occlusion)" real_camera --real-camera
row "priors all wrong (centre 5 cm off, rate reversed and doubled)" prior_all_wrong --scene stacking-example/scenes/prior_all_wrong.toml
row "prior rate reversed" prior_reversed --scene stacking-example/scenes/prior_rate_reversed.toml
row "crowded, random, 8 cm apart (static task)" crowded_8 --scene stacking-example/scenes/crowded_8cm.toml --dynamic-strategy none
row "crowded, random, 7 cm apart (static task)" crowded_7 --scene stacking-example/scenes/crowded_7cm.toml --dynamic-strategy none
row "crowded, 2 x 2 cluster 5 mm apart, needs a push (static task)" crowded_cluster --scene stacking-example/scenes/crowded_cluster.toml --dynamic-strategy none
row "randomised scenes" randomized --randomize
stamp="$(date -u '+%Y-%m-%d %H:%M UTC') on $(uname -n) ($(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'))"
for f in $files; do
    # One --row per line of $rows.
    echo "$rows" | {
        set --
        while IFS= read -r r; do set -- "$@" --row "$r"; done
        cargo run --release -q -p reach-stacking -- figures "$@" --stamp "$stamp" --into "$f"
    }
    echo "figures: $f"
done
