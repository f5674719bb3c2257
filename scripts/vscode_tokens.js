// Tokenises a campaign with vscode-textmate and vscode-oniguruma, the engine VS Code runs
// TextMate grammars with, and compares the scopes of the lines the editor-grammar snapshot
// shows (tests/snapshots/editor_grammar__*.snap, made with syntect) with what VS Code gives.
// Usage: node vscode_tokens.js MODULES GRAMMAR CAMPAIGN SNAPSHOT; exit 1 on any difference.
'use strict';
const fs = require('fs');
const path = require('path');
const [modules, grammarPath, campaignPath, snapshotPath] = process.argv.slice(2);
const vsctm = require(path.join(modules, 'vscode-textmate'));
const oniguruma = require(path.join(modules, 'vscode-oniguruma'));

async function main() {
  const wasm = fs.readFileSync(path.join(modules, 'vscode-oniguruma', 'release', 'onig.wasm')).buffer;
  await oniguruma.loadWASM(wasm);
  const registry = new vsctm.Registry({
    onigLib: Promise.resolve({
      createOnigScanner: (sources) => new oniguruma.OnigScanner(sources),
      createOnigString: (s) => new oniguruma.OnigString(s),
    }),
    loadGrammar: async (scope) =>
      scope === 'source.camp'
        ? vsctm.parseRawGrammar(fs.readFileSync(grammarPath, 'utf8'), grammarPath)
        : null,
  });
  const grammar = await registry.loadGrammar('source.camp');
  const text = fs.readFileSync(campaignPath, 'utf8');
  const lines = text.split('\n');
  // Every line's tokens: adjacent tokens of the same scopes merged, each trimmed, white space
  // left out, the root scope dropped (as the snapshot shows them).
  let stack = vsctm.INITIAL;
  const tokensOf = [];
  for (const line of lines) {
    const result = grammar.tokenizeLine(line, stack);
    stack = result.ruleStack;
    const merged = [];
    for (const t of result.tokens) {
      const scopes = t.scopes.filter((s) => s !== 'source.camp').join(' ');
      const piece = line.slice(t.startIndex, t.endIndex);
      const last = merged[merged.length - 1];
      if (last && last.scopes === scopes) {
        last.text += piece;
      } else {
        merged.push({ text: piece, scopes });
      }
    }
    tokensOf.push(merged.map((t) => ({ text: t.text.trim(), scopes: t.scopes })).filter((t) => t.text !== ''));
  }
  const snapshot = fs.readFileSync(snapshotPath, 'utf8').split('\n---\n').slice(1).join('\n---\n');
  let shown = '';
  let compared = 0;
  for (const wanted of snapshot.split('\n')) {
    if (wanted === '' || wanted.startsWith('    ')) continue;
    const index = lines.findIndex((l) => l.trim() === wanted);
    if (index < 0) {
      console.error(`vscode_tokens: no line of ${campaignPath} reads ${JSON.stringify(wanted)}`);
      process.exit(1);
    }
    shown += `${wanted}\n`;
    for (const t of tokensOf[index]) shown += `    ${t.text.padEnd(28)} ${t.scopes}\n`;
    compared += 1;
  }
  if (shown.trimEnd() !== snapshot.trimEnd()) {
    const a = snapshot.trimEnd().split('\n');
    const b = shown.trimEnd().split('\n');
    for (let i = 0; i < Math.max(a.length, b.length); i++) {
      if (a[i] !== b[i]) {
        console.error(`vscode_tokens: line ${i + 1} differs\n  syntect: ${a[i]}\n  vscode:  ${b[i]}`);
        break;
      }
    }
    process.exit(1);
  }
  if (compared === 0) {
    console.error(`vscode_tokens: ${snapshotPath} shows no lines`);
    process.exit(1);
  }
  console.log(`vscode_tokens: ${compared} lines scoped as the snapshot has them, ${lines.length} tokenised`);
}

main().catch((e) => {
  console.error(`vscode_tokens: ${e.stack || e}`);
  process.exit(1);
});
