#!/usr/bin/env bash
# Every output of the three campaigns, written into DIR for a byte-for-byte comparison of two
# builds (a refactoring changes none of them):
#   scripts/all_outputs.sh /tmp/before; (change, build); scripts/all_outputs.sh /tmp/after
#   diff -r /tmp/before /tmp/after
# run, plan (text and JSON), plan --predict, check, a second seed and diff, simulate, run on
# the simulated files, and apply of a step file and of calibration.toml. Everything is written
# under one fixed staging path and moved to DIR, so paths recorded in the outputs agree.
set -u
cd "$(dirname "$0")/.."
bin=target/release/fluxcamp
[ -x "$bin" ] || { echo "all_outputs: build first (cargo build --release)" >&2; exit 2; }
target=${1:?usage: scripts/all_outputs.sh DIR}
stage=${TMPDIR:-/tmp}/fluxcamp-all-outputs
rm -rf "$stage" "$target"
mkdir -p "$stage"
for campaign in campaigns/mascot_2014.camp campaigns/tern_2026.camp examples/minimal.camp; do
    name=$(basename "$campaign" .camp)
    "$bin" run "$campaign" --out "$stage/$name" >"$stage/$name.run.stdout" 2>"$stage/$name.run.stderr"
    echo "run $name $?" >>"$stage/codes"
    "$bin" plan "$campaign" --format json >"$stage/$name.plan.json" 2>"$stage/$name.plan.stderr"
    echo "plan $name $?" >>"$stage/codes"
    "$bin" plan "$campaign" >"$stage/$name.plan.txt" 2>>"$stage/$name.plan.stderr"
    "$bin" plan "$campaign" --predict --format json >"$stage/$name.predict.json" 2>"$stage/$name.predict.stderr"
    echo "predict $name $?" >>"$stage/codes"
    "$bin" check "$campaign" >"$stage/$name.check.txt" 2>&1
    echo "check $name $?" >>"$stage/codes"
done
"$bin" run campaigns/mascot_2014.camp --seed 2015 --out "$stage/mascot_2015" >/dev/null 2>&1
"$bin" diff "$stage/mascot_2014" "$stage/mascot_2015" >"$stage/diff.txt" 2>&1
echo "diff $?" >>"$stage/codes"
"$bin" diff "$stage/mascot_2014" "$stage/mascot_2015" --format json >"$stage/diff.json" 2>&1
"$bin" simulate campaigns/tern_2026.camp --out "$stage/tern_data" >/dev/null 2>&1
echo "simulate $?" >>"$stage/codes"
"$bin" run campaigns/tern_2026.camp --data "$stage/tern_data" --out "$stage/tern_recorded" >/dev/null 2>&1
echo "run data $?" >>"$stage/codes"
file=$(ls "$stage"/tern_data/*/*.csv | head -1)
"$bin" apply "$stage/tern_2026/calibration.toml" "$file" --out "$stage/applied.csv" >/dev/null 2>&1
echo "apply $?" >>"$stage/codes"
"$bin" apply "$stage/tern_2026/parameters/lin_20.toml" "$file" --out "$stage/applied_step.csv" >/dev/null 2>&1
echo "apply step $?" >>"$stage/codes"
mv "$stage" "$target"
