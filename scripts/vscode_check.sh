#!/usr/bin/env bash
# The VS Code extension as VS Code gets it: packaged by vsce into a .vsix (with its language
# client, licence and grammar), and its grammar tokenised by vscode-textmate, the engine VS Code
# runs it with, agreeing line by line with the editor-grammar snapshot that syntect makes in
# `cargo test` (scripts/vscode_tokens.js). Needs node and npm (Debian: nodejs, npm) and the
# npm registry. Usage: scripts/vscode_check.sh [OUT_DIR] (the .vsix is left there).
set -euo pipefail
cd "$(dirname "$0")/.."
fail() {
    echo "vscode_check: FAIL: $*" >&2
    exit 1
}
command -v node >/dev/null 2>&1 || fail "no node on PATH (apt-get install -y nodejs npm)"
command -v npm >/dev/null 2>&1 || fail "no npm on PATH (apt-get install -y npm)"
out="${1:-$(mktemp -d)}"
mkdir -p "$out"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# The tools, pinned, in a folder of their own so that none of them is packaged.
mkdir "$work/tools"
(cd "$work/tools" && npm init -y >/dev/null &&
    npm install --no-audit --no-fund --loglevel=error \
        @vscode/vsce@3.9.2 vscode-textmate@9.4.0 vscode-oniguruma@2.0.1 >/dev/null) ||
    fail "npm could not install vsce, vscode-textmate and vscode-oniguruma"

# The extension with its one dependency, packaged without a question asked.
cp -r editors/vscode "$work/extension"
(cd "$work/extension" && npm install --no-audit --no-fund --omit=dev --loglevel=error >/dev/null) ||
    fail "npm could not install the extension's dependencies"
(cd "$work/extension" &&
    "$work/tools/node_modules/.bin/vsce" package --allow-missing-repository \
        --out "$out/fluxcamp.vsix" </dev/null) || fail "vsce package failed"
python3 - "$out/fluxcamp.vsix" <<'PY' || fail "the .vsix lacks a file the extension needs"
import sys, zipfile
names = set(zipfile.ZipFile(sys.argv[1]).namelist())
needed = [
    "extension/package.json",
    "extension/extension.js",
    "extension/LICENSE.txt",
    "extension/language-configuration.json",
    "extension/syntaxes/camp.tmLanguage.json",
    "extension/node_modules/vscode-languageclient/package.json",
]
missing = [n for n in needed if n not in names]
if missing:
    print("missing from the .vsix:", missing, file=sys.stderr)
    sys.exit(1)
print(f"vscode_check: {sys.argv[1]} holds {len(names)} files, among them all the extension needs")
PY

node scripts/vscode_tokens.js "$work/tools/node_modules" editors/vscode/syntaxes/camp.tmLanguage.json \
    campaigns/mascot_2014.camp tests/snapshots/editor_grammar__mascot_highlights_as_an_editor_shows_it.snap ||
    fail "VS Code's tokeniser scopes the campaign otherwise than the snapshot"
echo "vscode_check: ok"
