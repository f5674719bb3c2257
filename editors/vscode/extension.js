// Starts `fluxcamp lsp` for .camp files: diagnostics, definitions, hover, completion, outline
// and formatting all come from the language server.
const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

exports.activate = () => {
  const command = vscode.workspace.getConfiguration("fluxcamp").get("path") || "fluxcamp";
  client = new LanguageClient(
    "fluxcamp",
    "fluxcamp",
    { command, args: ["lsp"] },
    { documentSelector: [{ scheme: "file", language: "camp" }, { scheme: "untitled", language: "camp" }] }
  );
  return client.start();
};

exports.deactivate = () => client?.stop();
