#!/usr/bin/env bash
# Renders the MASCOT report in headless Chromium and checks what a reader would see.
#
#   scripts/screenshot_report.sh [OUT]     (OUT defaults to out/screenshot)
#
# Builds the release binary, runs `fluxcamp run campaigns/mascot_2014.camp --out OUT`, then
# writes OUT/report.png (one tall screenshot), OUT/report.pdf (the whole page) and
# OUT/report.dom.html (the DOM after load), and fails unless:
#   - the PNG and the PDF exist and are not trivially small,
#   - the DOM loaded (it has the report's body and a heading),
#   - when OUT/figures/ exists: the DOM holds at least one <svg, and as many as there are
#     figures written by this run,
#   - no markup shows as text on the page (a tag escaped into the text, like a literal <br>).
# Environment: CHROMIUM (browser command, default chromium), SCREENSHOT_HEIGHT (window height
# in CSS pixels, default 8000), SCREENSHOT_TIMEOUT_S (limit of each Chromium launch, default
# 120), FLUXCAMP_BIN (a fluxcamp binary to use instead of building one), CARGO_TARGET_DIR (as
# for cargo). See docs/report-rendering.md.
set -euo pipefail

fail() {
    echo "screenshot_report: FAIL: $*" >&2
    exit 1
}

cd "$(dirname "${BASH_SOURCE[0]}")/.."

OUT="${1:-out/screenshot}"
CHROMIUM="${CHROMIUM:-chromium}"
HEIGHT="${SCREENSHOT_HEIGHT:-8000}"
TIMEOUT_S="${SCREENSHOT_TIMEOUT_S:-120}"
MIN_PNG_BYTES=50000
MIN_PDF_BYTES=10000

command -v "$CHROMIUM" >/dev/null 2>&1 ||
    fail "no '$CHROMIUM' on PATH; install Debian's package: apt-get install -y chromium"
command -v timeout >/dev/null 2>&1 || fail "no 'timeout' (coreutils) on PATH"

# FLUXCAMP_BIN names a binary already built (CI's, from its test build); else build one.
if [[ -n "${FLUXCAMP_BIN:-}" ]]; then
    BIN="$FLUXCAMP_BIN"
else
    cargo build --release --quiet
    BIN="${CARGO_TARGET_DIR:-target}/release/fluxcamp"
fi
[[ -x "$BIN" ]] || fail "no binary at $BIN"

mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"
SCRATCH="$(mktemp -d)"
trap 'rm -rf "$SCRATCH"' EXIT
rm -f "$OUT/report.png" "$OUT/report.pdf" "$OUT/report.dom.html" "$OUT/chromium.log"
touch "$SCRATCH/before-run"

status=0
"$BIN" run campaigns/mascot_2014.camp --out "$OUT" || status=$?
case "$status" in
    0) ;;
    3) echo "screenshot_report: warning: some steps failed (exit 3); rendering the report anyway" >&2 ;;
    *) fail "fluxcamp run exited $status" ;;
esac
[[ -s "$OUT/report.html" ]] || fail "no $OUT/report.html"
URL="file://$OUT/report.html"

# One fresh profile per launch: Chromium refuses a profile another instance holds, and the
# default one under \$HOME may be missing or not writable.
chromium_run() {
    local profile
    profile="$(mktemp -d "$SCRATCH/profile.XXXXXX")"
    timeout "$TIMEOUT_S" "$CHROMIUM" --headless --no-sandbox --disable-gpu \
        --disable-background-networking --hide-scrollbars --no-first-run \
        --user-data-dir="$profile" "$@" 2>>"$OUT/chromium.log"
}

chromium_failed() {
    echo "--- last lines of $OUT/chromium.log:" >&2
    tail -n 20 "$OUT/chromium.log" >&2 || true
    fail "$*"
}

chromium_run --window-size="1280,$HEIGHT" --screenshot="$OUT/report.png" "$URL" >/dev/null ||
    chromium_failed "chromium --screenshot failed or timed out (exit $?)"
chromium_run --no-pdf-header-footer --print-to-pdf="$OUT/report.pdf" "$URL" >/dev/null ||
    chromium_failed "chromium --print-to-pdf failed or timed out (exit $?)"
chromium_run --dump-dom "$URL" >"$OUT/report.dom.html" ||
    chromium_failed "chromium --dump-dom failed or timed out (exit $?)"

# (a) the screenshot and the PDF
[[ -f "$OUT/report.png" ]] || chromium_failed "no screenshot at $OUT/report.png"
png_bytes=$(stat -c %s "$OUT/report.png")
[[ "$(head -c 8 "$OUT/report.png" | od -An -tx1 | tr -d ' \n')" == 89504e470d0a1a0a ]] ||
    fail "$OUT/report.png is not a PNG"
((png_bytes >= MIN_PNG_BYTES)) ||
    fail "$OUT/report.png is $png_bytes bytes (< $MIN_PNG_BYTES): a blank or failed render"
echo "screenshot_report: png $OUT/report.png: $png_bytes bytes (window 1280x$HEIGHT)"
[[ -f "$OUT/report.pdf" ]] || chromium_failed "no PDF at $OUT/report.pdf"
pdf_bytes=$(stat -c %s "$OUT/report.pdf")
[[ "$(head -c 5 "$OUT/report.pdf")" == "%PDF-" ]] || fail "$OUT/report.pdf is not a PDF"
((pdf_bytes >= MIN_PDF_BYTES)) ||
    fail "$OUT/report.pdf is $pdf_bytes bytes (< $MIN_PDF_BYTES): a blank or failed render"
echo "screenshot_report: pdf $OUT/report.pdf: $pdf_bytes bytes"

# (b) the DOM after load
grep -q '<body' "$OUT/report.dom.html" || fail "the dumped DOM has no <body>: the page did not load"
grep -q '<h1' "$OUT/report.dom.html" || fail "the dumped DOM has no <h1>: the report is missing"
svg_in_dom=$({ grep -o '<svg' "$OUT/report.dom.html" || true; } | wc -l)
if [[ -d "$OUT/figures" ]]; then
    figures=$(find "$OUT/figures" -maxdepth 1 -type f -name '*.svg' -newer "$SCRATCH/before-run" | wc -l)
    stale=$(find "$OUT/figures" -maxdepth 1 -type f ! -newer "$SCRATCH/before-run" | wc -l)
    ((stale == 0)) ||
        echo "screenshot_report: warning: $stale file(s) in $OUT/figures/ predate this run; not counted" >&2
    echo "screenshot_report: <svg elements in the DOM: $svg_in_dom; figures written to $OUT/figures/: $figures"
    ((svg_in_dom >= 1)) || fail "the report embeds no <svg> although $OUT/figures/ exists"
    ((svg_in_dom == figures)) ||
        fail "the report embeds $svg_in_dom <svg> elements but this run wrote $figures figures"
else
    echo "screenshot_report: <svg elements in the DOM: $svg_in_dom; $OUT/figures/ is absent, so the figure count is not checked"
fi
# (c) no markup shown as text: a tag the HTML writer escaped reads `&lt;br&gt;` in the DOM
literal=$({ grep -o '&lt;[A-Za-z/][^&]\{0,20\}' "$OUT/report.dom.html" || true; } | head -n 5)
[[ -z "$literal" ]] || fail "the page shows markup as text: $literal"
echo "screenshot_report: no literal markup in the page's text"
echo "screenshot_report: ok ($OUT/report.png, $OUT/report.pdf, $OUT/report.dom.html)"
