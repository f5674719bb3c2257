#!/usr/bin/env bash
# Checks a Neovim set-up (SETUP, default editors/neovim/fluxcamp.lua, written for 0.7 on) in a
# Neovim (NVIM, default the nvim on PATH; Debian 12's is 0.7.2): headless, on a copy of
# examples/minimal.camp with one keyword misspelt, the language server starts, attaches to the
# buffer and publishes its diagnostics. editors/neovim/fluxcamp-0.11.lua wants a Neovim of 0.11
# or later (scripts/neovim_current.sh fetches one). Needs a fluxcamp binary (FLUXCAMP_BIN,
# default target/release/fluxcamp). Exit 0 when all held, 1 when one did not, 2 when it cannot run.
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${FLUXCAMP_BIN:-target/release/fluxcamp}"
nvim="${NVIM:-nvim}"
setup="${SETUP:-editors/neovim/fluxcamp.lua}"
command -v "$nvim" >/dev/null 2>&1 || { echo "neovim_check: no $nvim (apt-get install -y neovim)" >&2; exit 2; }
[ -f "$setup" ] || { echo "neovim_check: no set-up file $setup" >&2; exit 2; }
[ -x "$bin" ] || { echo "neovim_check: no fluxcamp at $bin (cargo build --release)" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/bin"
ln -s "$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")" "$work/bin/fluxcamp"
sed 's/^position 1/positionn 1/' examples/minimal.camp > "$work/broken.camp"
report="$work/report.txt"
# shellcheck disable=SC2016
PATH="$work/bin:$PATH" HOME="$work" timeout 60 "$nvim" --headless --clean \
    -c "luafile $setup" \
    -c "edit $work/broken.camp" \
    -c 'lua vim.wait(10000, function() return #vim.diagnostic.get(0) > 0 end)' \
    -c "lua local c = (vim.lsp.get_clients or vim.lsp.get_active_clients)(); local d = vim.diagnostic.get(0);
        local f = io.open('$report', 'w'); f:write(#c, ' ', tostring(c[1] and vim.lsp.buf_is_attached(0, c[1].id)), ' ', vim.bo.filetype, ' ', #d, '\n');
        for _, x in ipairs(d) do f:write(x.message:gsub('\n', ' '), '\n') end; f:close()" \
    -c 'qa!' >/dev/null 2>&1 || { echo "neovim_check: FAIL: nvim exited $?" >&2; exit 1; }
[ -s "$report" ] || { echo "neovim_check: FAIL: nvim wrote no report" >&2; exit 1; }
read -r clients attached filetype diagnostics < "$report"
echo "neovim_check: $("$nvim" --version | head -n 1), $setup: clients $clients, attached $attached, filetype $filetype, diagnostics $diagnostics"
[ "$clients" = 1 ] && [ "$attached" = true ] && [ "$filetype" = camp ] ||
    { echo "neovim_check: FAIL: the language server did not attach" >&2; exit 1; }
[ "$diagnostics" -ge 1 ] && grep -q "positionn" "$report" ||
    { echo "neovim_check: FAIL: no diagnostic names the misspelt keyword:" >&2; cat "$report" >&2; exit 1; }
echo "neovim_check: ok"
