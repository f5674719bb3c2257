//! `fluxcamp lsp`: a language server for campaign files over stdio.
//!
//! Diagnostics are published as the client's text changes (the same `check` as the command
//! line, with the campaign's sources resolved beside the file); go-to-definition and
//! find-references follow steps, positions, programs and measurement files; hover explains
//! what it is on; completion offers the block's keywords, units and the campaign's names;
//! document symbols outline the file; formatting is `fluxcamp fmt`; code actions apply the
//! corrections diagnostics carry (`actions`); rename follows the same names as the references
//! (`rename`); semantic tokens say what each word is (`tokens`). Positions count UTF-8 bytes
//! when the client offers that, else UTF-16 units as the protocol's default.
//!
//! The server is synchronous (`lsp-server`): one loop owns the documents, and each change is
//! checked whole (a campaign checks in well under a millisecond per kilobyte).

mod actions;
pub mod complete;
pub mod hover;
pub mod lines;
mod rename;
pub mod symbols;
pub mod tokens;

use std::collections::HashMap;
use std::path::PathBuf;

use lsp_server::{Connection, ErrorCode, Message, Notification, Request, RequestId, Response};
use lsp_types::notification::Notification as _;
use lsp_types::request::Request as _;
use lsp_types::{
    CompletionOptions, Diagnostic as LspDiagnostic, DiagnosticRelatedInformation,
    DiagnosticSeverity, DocumentSymbol, GotoDefinitionResponse, Hover, HoverContents, Location,
    MarkupContent, MarkupKind, NumberOrString, OneOf, PositionEncodingKind,
    PublishDiagnosticsParams, ServerCapabilities, SymbolKind, TextDocumentSyncCapability,
    TextDocumentSyncKind, TextEdit, Uri,
};

use crate::check::Severity;
use crate::syntax::{Campaign, Span};
use document::Document;
use lines::{Encoding, Lines};

mod document;

/// The local path of a `file:` URI, percent-decoded.
pub fn uri_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file://")?;
    let rest = rest.strip_prefix("localhost").unwrap_or(rest);
    let bytes = rest.as_bytes();
    let mut decoded = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            decoded.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            decoded.push(bytes[i]);
            i += 1;
        }
    }
    Some(PathBuf::from(String::from_utf8(decoded).ok()?))
}

/// Serves the language server protocol on stdin and stdout until the client exits.
pub fn run_stdio() -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let (connection, io) = Connection::stdio();
    serve(connection)?;
    io.join()?;
    Ok(())
}

/// The encoding both sides can use: UTF-8 if the client offers it, else UTF-16.
fn negotiate(params: &serde_json::Value) -> Encoding {
    let offered = params
        .pointer("/capabilities/general/positionEncodings")
        .and_then(|v| v.as_array())
        .is_some_and(|list| list.iter().any(|e| e == "utf-8"));
    if offered {
        Encoding::Utf8
    } else {
        Encoding::Utf16
    }
}

fn capabilities(encoding: Encoding) -> ServerCapabilities {
    ServerCapabilities {
        position_encoding: Some(match encoding {
            Encoding::Utf8 => PositionEncodingKind::UTF8,
            Encoding::Utf16 => PositionEncodingKind::UTF16,
        }),
        text_document_sync: Some(TextDocumentSyncCapability::Kind(TextDocumentSyncKind::FULL)),
        definition_provider: Some(OneOf::Left(true)),
        references_provider: Some(OneOf::Left(true)),
        hover_provider: Some(lsp_types::HoverProviderCapability::Simple(true)),
        completion_provider: Some(CompletionOptions {
            trigger_characters: Some(vec!["[".into(), "'".into(), " ".into()]),
            ..CompletionOptions::default()
        }),
        document_symbol_provider: Some(OneOf::Left(true)),
        document_formatting_provider: Some(OneOf::Left(true)),
        code_action_provider: Some(lsp_types::CodeActionProviderCapability::Simple(true)),
        semantic_tokens_provider: Some(
            lsp_types::SemanticTokensServerCapabilities::SemanticTokensOptions(
                lsp_types::SemanticTokensOptions {
                    legend: tokens::legend(),
                    full: Some(lsp_types::SemanticTokensFullOptions::Bool(true)),
                    range: None,
                    work_done_progress_options: lsp_types::WorkDoneProgressOptions::default(),
                },
            ),
        ),
        rename_provider: Some(OneOf::Right(lsp_types::RenameOptions {
            prepare_provider: Some(true),
            work_done_progress_options: lsp_types::WorkDoneProgressOptions::default(),
        })),
        ..ServerCapabilities::default()
    }
}

/// Serves one connection: the handshake, then requests and notifications until `exit`. Takes
/// the connection by value, so that its sender is dropped (and the writer thread ends) when
/// the loop returns.
pub fn serve(connection: Connection) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let (id, params) = connection.initialize_start()?;
    let encoding = negotiate(&params);
    let result = serde_json::json!({
        "capabilities": capabilities(encoding),
        "serverInfo": { "name": "fluxcamp", "version": env!("CARGO_PKG_VERSION") },
    });
    connection.initialize_finish(id, result)?;
    let mut server = Server {
        documents: HashMap::new(),
        encoding,
        connection: &connection,
    };
    for message in &connection.receiver {
        match message {
            Message::Request(request) => {
                if connection.handle_shutdown(&request)? {
                    return Ok(());
                }
                server.request(request)?;
            }
            Message::Notification(n) => server.notification(n)?,
            Message::Response(_) => {}
        }
    }
    Ok(())
}

type Sent = Result<(), Box<dyn std::error::Error + Send + Sync>>;

struct Server<'c> {
    documents: HashMap<String, Document>,
    encoding: Encoding,
    connection: &'c Connection,
}

/// The `textDocument.uri` and `position` of a request's parameters.
fn at(params: &serde_json::Value) -> Option<(String, lsp_types::Position)> {
    let uri = params.pointer("/textDocument/uri")?.as_str()?.to_owned();
    let position = serde_json::from_value(params.get("position")?.clone()).ok()?;
    Some((uri, position))
}

impl Server<'_> {
    fn send(&self, message: impl Into<Message>) -> Sent {
        self.connection.sender.send(message.into())?;
        Ok(())
    }

    fn notification(&mut self, n: Notification) -> Sent {
        use lsp_types::notification::{
            DidChangeTextDocument, DidCloseTextDocument, DidOpenTextDocument,
        };
        match n.method.as_str() {
            DidOpenTextDocument::METHOD => {
                let p: lsp_types::DidOpenTextDocumentParams = serde_json::from_value(n.params)?;
                self.update(p.text_document.uri, p.text_document.text)
            }
            DidChangeTextDocument::METHOD => {
                let p: lsp_types::DidChangeTextDocumentParams = serde_json::from_value(n.params)?;
                // Full synchronisation: the last change is the whole text.
                match p.content_changes.into_iter().last() {
                    Some(change) => self.update(p.text_document.uri, change.text),
                    None => Ok(()),
                }
            }
            DidCloseTextDocument::METHOD => {
                let p: lsp_types::DidCloseTextDocumentParams = serde_json::from_value(n.params)?;
                self.documents.remove(p.text_document.uri.as_str());
                self.publish(p.text_document.uri, Vec::new())
            }
            _ => Ok(()),
        }
    }

    fn update(&mut self, uri: Uri, text: String) -> Sent {
        let path = uri_path(uri.as_str());
        let doc = Document::new(text, path.as_deref());
        let diagnostics = self.diagnostics(&uri, &doc);
        self.documents.insert(uri.as_str().to_owned(), doc);
        self.publish(uri, diagnostics)
    }

    fn publish(&self, uri: Uri, diagnostics: Vec<LspDiagnostic>) -> Sent {
        let params = PublishDiagnosticsParams {
            uri,
            diagnostics,
            version: None,
        };
        self.send(Notification::new(
            lsp_types::notification::PublishDiagnostics::METHOD.to_owned(),
            params,
        ))
    }

    fn diagnostics(&self, uri: &Uri, doc: &Document) -> Vec<LspDiagnostic> {
        let lines = Lines::new(&doc.text, self.encoding);
        doc.checked
            .diagnostics
            .iter()
            .map(|d| lsp_diagnostic(d, &lines, uri))
            .collect()
    }

    fn request(&mut self, request: Request) -> Sent {
        use lsp_types::request::{
            Completion, DocumentSymbolRequest, Formatting, GotoDefinition, HoverRequest, References,
        };
        let id = request.id.clone();
        let result = match request.method.as_str() {
            GotoDefinition::METHOD => self.definition(&request.params, false),
            References::METHOD => self.definition(&request.params, true),
            HoverRequest::METHOD => self.hover(&request.params),
            Completion::METHOD => self.completion(&request.params),
            DocumentSymbolRequest::METHOD => self.symbols(&request.params),
            Formatting::METHOD => self.formatting(&request.params),
            lsp_types::request::CodeActionRequest::METHOD => self.code_actions(&request.params),
            lsp_types::request::SemanticTokensFullRequest::METHOD => {
                self.semantic_tokens(&request.params)
            }
            lsp_types::request::PrepareRenameRequest::METHOD => {
                self.prepare_rename(&request.params)
            }
            lsp_types::request::Rename::METHOD => match self.rename(&request.params) {
                Ok(edit) => edit,
                Err(why) => {
                    return self.send(Response::new_err(id, ErrorCode::RequestFailed as i32, why));
                }
            },
            other => {
                return self.send(Response::new_err(
                    id,
                    ErrorCode::MethodNotFound as i32,
                    format!("fluxcamp does not answer {other}"),
                ));
            }
        };
        self.answer(id, result)
    }

    fn answer(&self, id: RequestId, result: serde_json::Value) -> Sent {
        self.send(Response::new_ok(id, result))
    }

    fn document(&self, params: &serde_json::Value) -> Option<(&Document, Uri)> {
        let uri = params.pointer("/textDocument/uri")?.as_str()?;
        let doc = self.documents.get(uri)?;
        Some((doc, uri.parse().ok()?))
    }

    fn definition(&self, params: &serde_json::Value, all: bool) -> serde_json::Value {
        let found = (|| {
            let (_, position) = at(params)?;
            let (doc, uri) = self.document(params)?;
            let lines = Lines::new(&doc.text, self.encoding);
            let here = doc.index.at(lines.offset(position))?;
            let location = |span: Span| Location::new(uri.clone(), lines.range(span));
            if all {
                let with_declaration = params
                    .pointer("/context/includeDeclaration")
                    .and_then(|v| v.as_bool())
                    .unwrap_or(true);
                let locations: Vec<Location> = doc
                    .index
                    .occurrences_of(here.kind, &here.name)
                    .filter(|o| with_declaration || !o.declaration)
                    .map(|o| location(o.span))
                    .collect();
                serde_json::to_value(locations).ok()
            } else {
                let declaration = doc.index.declaration(here.kind, &here.name)?;
                serde_json::to_value(GotoDefinitionResponse::Scalar(location(declaration.span)))
                    .ok()
            }
        })();
        found.unwrap_or(serde_json::Value::Null)
    }

    fn hover(&self, params: &serde_json::Value) -> serde_json::Value {
        let found = (|| {
            let (_, position) = at(params)?;
            let (doc, _) = self.document(params)?;
            let lines = Lines::new(&doc.text, self.encoding);
            let (text, span) = hover::hover(doc, lines.offset(position))?;
            serde_json::to_value(Hover {
                contents: HoverContents::Markup(MarkupContent {
                    kind: MarkupKind::Markdown,
                    value: text,
                }),
                range: Some(lines.range(span)),
            })
            .ok()
        })();
        found.unwrap_or(serde_json::Value::Null)
    }

    fn completion(&self, params: &serde_json::Value) -> serde_json::Value {
        let found = (|| {
            let (_, position) = at(params)?;
            let (doc, _) = self.document(params)?;
            let lines = Lines::new(&doc.text, self.encoding);
            serde_json::to_value(complete::complete(doc, lines.offset(position))).ok()
        })();
        found.unwrap_or(serde_json::Value::Null)
    }

    fn symbols(&self, params: &serde_json::Value) -> serde_json::Value {
        let found = (|| {
            let (doc, _) = self.document(params)?;
            let lines = Lines::new(&doc.text, self.encoding);
            serde_json::to_value(outline(doc.campaign.as_ref()?, &lines)).ok()
        })();
        found.unwrap_or(serde_json::Value::Null)
    }

    fn semantic_tokens(&self, params: &serde_json::Value) -> serde_json::Value {
        self.document(params)
            .and_then(|(doc, _)| {
                let lines = Lines::new(&doc.text, self.encoding);
                serde_json::to_value(tokens::tokens(doc, &lines)).ok()
            })
            .unwrap_or(serde_json::Value::Null)
    }

    fn formatting(&self, params: &serde_json::Value) -> serde_json::Value {
        let found = (|| {
            let (doc, _) = self.document(params)?;
            let formatted = crate::syntax::format::format(&doc.text).ok()?;
            let lines = Lines::new(&doc.text, self.encoding);
            let edits = if formatted == doc.text {
                Vec::new()
            } else {
                vec![TextEdit::new(lines.whole(), formatted)]
            };
            serde_json::to_value(edits).ok()
        })();
        // A file that does not parse is not formatted: no edits, as taplo answers.
        found.unwrap_or(serde_json::Value::Null)
    }
}

/// A diagnostic as the protocol has it: the primary label in the message, the help on its own
/// line, the other labels as related information.
fn lsp_diagnostic(
    d: &crate::diagnostic::Diagnostic,
    lines: &Lines<'_>,
    uri: &Uri,
) -> LspDiagnostic {
    let related: Vec<DiagnosticRelatedInformation> = d
        .labels
        .iter()
        .skip(1)
        .filter(|l| !l.text.is_empty())
        .map(|l| DiagnosticRelatedInformation {
            location: Location::new(uri.clone(), lines.range(l.span)),
            message: l.text.clone(),
        })
        .collect();
    let mut message = d.message.clone();
    if let Some(label) = d.labels.first().filter(|l| !l.text.is_empty()) {
        message.push_str(&format!(" ({})", label.text));
    }
    if let Some(help) = &d.help {
        message.push_str(&format!("\nhelp: {help}"));
    }
    LspDiagnostic {
        range: lines.range(d.primary_span()),
        severity: Some(match d.severity {
            Severity::Error => DiagnosticSeverity::ERROR,
            Severity::Warning => DiagnosticSeverity::WARNING,
            Severity::Note => DiagnosticSeverity::INFORMATION,
        }),
        code: Some(NumberOrString::String(d.code.to_owned())),
        source: Some("fluxcamp".to_owned()),
        message,
        related_information: (!related.is_empty()).then_some(related),
        ..LspDiagnostic::default()
    }
}

/// The outline of a campaign: its blocks, positions, programs, days with their files, steps.
fn outline(campaign: &Campaign, lines: &Lines<'_>) -> Vec<DocumentSymbol> {
    #[allow(deprecated)] // `deprecated` is a required field of the type, not a use of it.
    let symbol = |name: String,
                  detail: Option<String>,
                  kind: SymbolKind,
                  span: Span,
                  name_span: Span,
                  children: Vec<DocumentSymbol>| DocumentSymbol {
        name,
        detail,
        kind,
        tags: None,
        deprecated: None,
        range: lines.range(span),
        selection_range: lines.range(name_span),
        children: (!children.is_empty()).then_some(children),
    };
    let mut out = Vec::new();
    if let Some(h) = &campaign.header {
        out.push(symbol(
            h.title.value.clone(),
            Some("campaign".into()),
            SymbolKind::NAMESPACE,
            h.span,
            h.title.span,
            Vec::new(),
        ));
    }
    if let Some(i) = &campaign.instrument {
        out.push(symbol(
            "instrument".into(),
            None,
            SymbolKind::OBJECT,
            i.span,
            i.span,
            Vec::new(),
        ));
    }
    for p in &campaign.positions {
        out.push(symbol(
            format!("position {}", p.name.value),
            p.title.as_ref().map(|t| t.value.clone()),
            SymbolKind::ENUM_MEMBER,
            p.span,
            p.name.span,
            Vec::new(),
        ));
    }
    for p in &campaign.programs {
        out.push(symbol(
            p.name.value.clone(),
            Some(format!("program, {}", p.kind.value.keyword())),
            SymbolKind::MODULE,
            p.span,
            p.name.span,
            Vec::new(),
        ));
    }
    for day in &campaign.days {
        let files = day
            .rows
            .iter()
            .map(|r| {
                symbol(
                    r.file.value.clone(),
                    Some(r.program.value.clone()),
                    SymbolKind::FILE,
                    r.span,
                    r.file.span,
                    Vec::new(),
                )
            })
            .collect();
        out.push(symbol(
            format!("day {}", day.date.value),
            None,
            SymbolKind::EVENT,
            day.span,
            day.date.span,
            files,
        ));
    }
    for s in &campaign.steps {
        out.push(symbol(
            s.name.value.clone(),
            Some(match &s.section {
                Some(section) => format!("{}, {}", s.kind.keyword(), section.value),
                None => s.kind.keyword().to_owned(),
            }),
            SymbolKind::FUNCTION,
            s.span,
            s.name.span,
            Vec::new(),
        ));
    }
    out
}
