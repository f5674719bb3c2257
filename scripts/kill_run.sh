#!/usr/bin/env bash
# Fault injection: `fluxcamp run` killed with SIGKILL at random moments, over an output folder
# that holds an earlier run. After every kill the folder must hold one run whole (the earlier
# one or the new one, never a mix): results.json, report.md and report.html of the same seed,
# every parameter file and figure the results name, the marker, nothing partial. The next
# complete run must leave no staging or parked folder beside it.
#
# Usage: scripts/kill_run.sh [KILLS] [WORK_DIR]   (default 25 kills, a temporary folder)
# Needs target/release/fluxcamp (cargo build --release) and python3 (its standard library reads
# the folders). Exit 0 when every check held, 1 when one did not, 2 when it cannot run.
set -euo pipefail
cd "$(dirname "$0")/.."
kills="${1:-25}"
work="${2:-$(mktemp -d)}"
bin="target/release/fluxcamp"
campaign="campaigns/mascot_2014.camp"
out="$work/out"
mkdir -p "$work"
[ -x "$bin" ] || { echo "kill_run: build first: cargo build --release" >&2; exit 2; }
command -v python3 >/dev/null 2>&1 ||
    { echo "kill_run: needs python3 to read the output folders (apt-get install -y python3)" >&2; exit 2; }

fail() { echo "kill_run: FAILED after kill $1: $2" >&2; exit 1; }

# One run whole: the seed of results.json is the seed report.md and report.html name, every
# figure report.md links exists, and the parameter files are one per result.
check_whole() {
    local k="$1"
    [ -f "$out/.fluxcamp-output" ] || fail "$k" "no marker"
    python3 - "$out" <<'PY' || fail "$k" "the folder is not one run"
import json, os, re, sys
out = sys.argv[1]
results = json.load(open(os.path.join(out, "results.json")))
seed = re.search(r"seed (\d+)", results["campaign"]["data_source"]).group(1)
for name in ("report.md", "report.html"):
    text = open(os.path.join(out, name)).read()
    found = re.search(r"seed (\d+)", text)
    assert found and found.group(1) == seed, f"{name} is of another run"
md = open(os.path.join(out, "report.md")).read()
for figure in re.findall(r"\(figures/([^)]+\.svg)\)", md):
    assert os.path.isfile(os.path.join(out, "figures", figure)), f"missing {figure}"
figures = set(os.listdir(os.path.join(out, "figures")))
linked = set(re.findall(r"\(figures/([^)]+\.svg)\)", md))
assert figures == linked, f"figures not of this report: {sorted(figures - linked)[:3]}"
steps = sum(len(results[k]) for k in ("linear", "offset", "frequency", "thermal"))
parameters = os.listdir(os.path.join(out, "parameters"))
assert len(parameters) == steps, f"{len(parameters)} parameter files for {steps} steps"
for root, _, files in os.walk(out):
    for f in files:
        assert not f.endswith(".partial"), f"partial file {f}"
PY
}

"$bin" run "$campaign" --seed 1 --out "$out" 2>/dev/null
check_whole 0
for k in $(seq 1 "$kills"); do
    seed=$((k % 2 + 1))
    "$bin" run "$campaign" --seed "$seed" --out "$out" 2>/dev/null &
    pid=$!
    # A moment between none and a whole run (about 0.4 s on two cores).
    sleep "0.$(( RANDOM % 45 ))"
    kill -9 "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
    check_whole "$k"
done
"$bin" run "$campaign" --seed 3 --out "$out" 2>/dev/null
check_whole end
leftovers=$(find "$work" -maxdepth 1 -name '.out.*' | wc -l)
[ "$leftovers" -eq 0 ] || fail end "$leftovers staging or parked folders left beside the outputs"
echo "kill_run: $kills kills, the output folder held one whole run every time"
