#!/bin/sh
# The README's benchmark table, regenerated from the benchmarks' own output (issue 16: figures
# that cannot go stale). Runs the criterion groups and every benchmark binary with --json,
# writes each JSON object under TARGET/bench-figures/, then `bench_figures` replaces the block
# between `<!-- bench-figures:begin -->` and `<!-- bench-figures:end -->` in each file given
# (default: README.md), stamped with the date, the machine and its load.
#
#   benches/figures.sh [--python] [FILE.md ...]
#
# --python also builds the Python wheel into a venv under TARGET (python/build.sh), installs
# roboticstoolbox-python there from the package registry and adds python/bench.py's row.
# Run from the repository's root on an idle machine: about 10 minutes on two cores.
set -eu
python=false
if [ "${1:-}" = "--python" ]; then
    python=true
    shift
fi
files=${*:-README.md}
target=${CARGO_TARGET_DIR:-benches/target}
out=$target/bench-figures
mkdir -p "$out"
rm -f "$out"/*.json
manifest=benches/Cargo.toml
load_before=$(cut -d' ' -f1-3 /proc/loadavg)

cargo build --release -q --manifest-path "$manifest" --bins
bin=$target/release
# Criterion: the groups the table reads (target/criterion/GROUP/FUNCTION/new/estimates.json).
cargo bench -q --manifest-path "$manifest" -p reach-bench-kinematics --bench panda_kinematics >/dev/null
cargo bench -q --manifest-path "$manifest" -p reach-bench-collision --bench panda_collision >/dev/null

"$bin/ik_benchmark" --json >"$out/ik.json"
"$bin/planning_benchmark" --json >"$out/planning.json"
"$bin/planning_benchmark" --queries ../shared/planning/mbm/queries --seeds 10 --limits vamp --batch --json >"$out/mbm.json"
# The same again from a build for AVX2 and FMA (VAMP's vectors need AVX2; the default
# x86-64 target has SSE2 only), in its own target folder so the two builds do not replace
# each other's artefacts.
RUSTFLAGS="${RUSTFLAGS:-} -C target-cpu=x86-64-v3" CARGO_TARGET_DIR="$target/x86-64-v3" \
    cargo build --release -q --manifest-path "$manifest" -p reach-bench-planning --bin planning_benchmark
"$target/x86-64-v3/release/planning_benchmark" --queries ../shared/planning/mbm/queries --seeds 10 --limits vamp --json >"$out/mbm_avx2.json"
fixtures=collision/tests/fixtures/vamp_panda
"$bin/planning_benchmark" --queries ../shared/planning/mbm/queries --seeds 2 --limits vamp \
    --urdf "$fixtures/panda.urdf" --srdf "$fixtures/panda.srdf" --package "meshes=$fixtures/meshes" \
    --base panda_link0 --tip panda_hand --json >"$out/mbm_urdf.json"
if [ -x "$bin/pose_goal_benchmark" ]; then
    "$bin/pose_goal_benchmark" --json >"$out/pose_goals.json"
fi
"$bin/trajectory_benchmark" --json >"$out/trajectory.json"
"$bin/robot_model_bench" --json >"$out/robot_model.json"
"$bin/description_benchmark" --json >"$out/description.json"

if $python; then
    venv=$target/bench-figures-venv
    [ -x "$venv/bin/python" ] || python/build.sh "$venv"
    "$venv/bin/python" -m pip install -q roboticstoolbox-python
    "$venv/bin/python" python/bench.py --json >"$out/python.json"
fi

stamp="$(date -u '+%Y-%m-%d %H:%M UTC') on $(uname -n) ($(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'); load average $load_before before, $(cut -d' ' -f1-3 /proc/loadavg) after)"
for f in $files; do
    "$bin/bench_figures" --dir "$out" --criterion "$target/criterion" --stamp "$stamp" --into "$f"
done
