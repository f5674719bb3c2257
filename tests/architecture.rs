//! The shape of the code, held as a test: no import circle between the files of `src/`, the
//! layer order ARCHITECTURE.md draws, and no file over 800 lines.
//!
//! An import is resolved to the file that *defines* the item, following re-exports (`pub use`)
//! and the imports a parent module makes, so a child naming `super::Thing` depends on the file
//! that declares `Thing`, not on the parent that re-exports it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use syn::visit::Visit;

/// The longest a file in `src/` may be, in lines.
const MAX_FILE_LINES: usize = 800;

/// The layers, top to bottom: a top-level module may import only from layers below its own
/// (and from itself). Modules on one line are peers and may not import each other.
const LAYERS: &[&[&str]] = &[
    &["cli"],
    &["interpret", "lsp"],
    &["check", "report"],
    &["results"],
    &["plan"],
    &["syntax", "data"],
    &["engine", "diagnostic"],
];

type ModPath = Vec<String>;

/// One `use` a module makes: the local name it binds and the absolute path it names.
#[derive(Debug, Clone)]
struct Import {
    name: String,
    target: ModPath,
    glob: bool,
}

/// A module, with the file it lives in (inline modules share their file).
#[derive(Debug, Default)]
struct Module {
    file: PathBuf,
    items: BTreeSet<String>,
    imports: Vec<Import>,
    /// Raw paths the module's code names, with the module path they were written in.
    paths: Vec<Vec<String>>,
}

struct Tree {
    modules: BTreeMap<ModPath, Module>,
}

fn src_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("src/ is readable")
        .map(|e| e.expect("a directory entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The module path of a file: `src/a/b.rs` and `src/a/b/mod.rs` are both `a::b`; `main.rs` is
/// the binary, named `main`.
fn module_path(file: &Path) -> ModPath {
    let relative = file.strip_prefix(src_dir()).expect("a file under src/");
    let mut parts: Vec<String> = relative
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    match parts.last().map(String::as_str) {
        Some("lib") | Some("mod") => {
            parts.pop();
        }
        _ => {}
    }
    parts
}

fn flatten_use(tree: &syn::UseTree, prefix: &mut Vec<String>, out: &mut Vec<Import>) {
    match tree {
        syn::UseTree::Path(p) => {
            prefix.push(p.ident.to_string());
            flatten_use(&p.tree, prefix, out);
            prefix.pop();
        }
        syn::UseTree::Name(n) => {
            let name = n.ident.to_string();
            let mut target = prefix.clone();
            if name != "self" {
                target.push(name.clone());
            }
            let name = if name == "self" {
                prefix.last().cloned().unwrap_or_default()
            } else {
                name
            };
            out.push(Import {
                name,
                target,
                glob: false,
            });
        }
        syn::UseTree::Rename(r) => {
            let mut target = prefix.clone();
            if r.ident != "self" {
                target.push(r.ident.to_string());
            }
            out.push(Import {
                name: r.rename.to_string(),
                target,
                glob: false,
            });
        }
        syn::UseTree::Glob(_) => out.push(Import {
            name: String::new(),
            target: prefix.clone(),
            glob: true,
        }),
        syn::UseTree::Group(g) => {
            for t in &g.items {
                flatten_use(t, prefix, out);
            }
        }
    }
}

/// Collects every path a module's code writes, including the `a::b` sequences inside macro
/// calls, whose tokens syn does not parse.
#[derive(Default)]
struct PathCollector {
    paths: Vec<Vec<String>>,
}

impl<'ast> Visit<'ast> for PathCollector {
    fn visit_path(&mut self, path: &'ast syn::Path) {
        let segments: Vec<String> = path.segments.iter().map(|s| s.ident.to_string()).collect();
        if segments.len() > 1 {
            self.paths.push(segments);
        }
        syn::visit::visit_path(self, path);
    }

    fn visit_macro(&mut self, mac: &'ast syn::Macro) {
        let tokens: Vec<proc_macro2::TokenTree> = flatten_tokens(mac.tokens.clone());
        let mut i = 0;
        while i < tokens.len() {
            if let proc_macro2::TokenTree::Ident(first) = &tokens[i] {
                let mut segments = vec![first.to_string()];
                let mut j = i + 1;
                while j + 2 < tokens.len() + 1 {
                    let colons = matches!((&tokens.get(j), &tokens.get(j + 1)),
                        (Some(proc_macro2::TokenTree::Punct(a)), Some(proc_macro2::TokenTree::Punct(b)))
                        if a.as_char() == ':' && b.as_char() == ':');
                    match (colons, tokens.get(j + 2)) {
                        (true, Some(proc_macro2::TokenTree::Ident(next))) => {
                            segments.push(next.to_string());
                            j += 3;
                        }
                        _ => break,
                    }
                }
                if segments.len() > 1 {
                    self.paths.push(segments);
                }
                i = j;
            } else {
                i += 1;
            }
        }
        syn::visit::visit_macro(self, mac);
    }
}

fn flatten_tokens(stream: proc_macro2::TokenStream) -> Vec<proc_macro2::TokenTree> {
    let mut out = Vec::new();
    for tree in stream {
        match tree {
            proc_macro2::TokenTree::Group(g) => {
                out.push(proc_macro2::TokenTree::Punct(proc_macro2::Punct::new(
                    ';',
                    proc_macro2::Spacing::Alone,
                )));
                out.extend(flatten_tokens(g.stream()));
                out.push(proc_macro2::TokenTree::Punct(proc_macro2::Punct::new(
                    ';',
                    proc_macro2::Spacing::Alone,
                )));
            }
            other => out.push(other),
        }
    }
    out
}

fn item_name(item: &syn::Item) -> Option<String> {
    Some(match item {
        syn::Item::Const(i) => i.ident.to_string(),
        syn::Item::Enum(i) => i.ident.to_string(),
        syn::Item::Fn(i) => i.sig.ident.to_string(),
        syn::Item::Macro(i) => i.ident.as_ref()?.to_string(),
        syn::Item::Mod(i) => i.ident.to_string(),
        syn::Item::Static(i) => i.ident.to_string(),
        syn::Item::Struct(i) => i.ident.to_string(),
        syn::Item::Trait(i) => i.ident.to_string(),
        syn::Item::TraitAlias(i) => i.ident.to_string(),
        syn::Item::Type(i) => i.ident.to_string(),
        syn::Item::Union(i) => i.ident.to_string(),
        _ => return None,
    })
}

/// Adds the module at `path` (whose items are `items`, in `file`) and its inline modules.
fn add_module(tree: &mut Tree, path: ModPath, file: &Path, items: &[syn::Item]) {
    let mut module = Module {
        file: file.to_path_buf(),
        ..Module::default()
    };
    for item in items {
        if let Some(name) = item_name(item) {
            module.items.insert(name);
        }
        match item {
            syn::Item::Use(u) => {
                let mut imports = Vec::new();
                flatten_use(&u.tree, &mut Vec::new(), &mut imports);
                module.imports.extend(imports);
            }
            syn::Item::Mod(m) => {
                if let Some((_, inner)) = &m.content {
                    let mut inner_path = path.clone();
                    inner_path.push(m.ident.to_string());
                    add_module(tree, inner_path, file, inner);
                }
            }
            _ => {
                let mut collector = PathCollector::default();
                collector.visit_item(item);
                module.paths.extend(collector.paths);
            }
        }
    }
    tree.modules.insert(path, module);
}

fn read_tree() -> (Tree, Vec<PathBuf>) {
    let mut files = Vec::new();
    rust_files(&src_dir(), &mut files);
    let mut tree = Tree {
        modules: BTreeMap::new(),
    };
    for file in &files {
        let text = std::fs::read_to_string(file).expect("a readable source file");
        let parsed = syn::parse_file(&text)
            .unwrap_or_else(|e| panic!("{} does not parse: {e}", file.display()));
        add_module(&mut tree, module_path(file), file, &parsed.items);
    }
    (tree, files)
}

impl Tree {
    /// The absolute form of a path written in `module`, or `None` when it names another crate
    /// or a local name that is not a module.
    fn absolute(&self, module: &ModPath, segments: &[String]) -> Option<ModPath> {
        let first = segments.first()?.as_str();
        let mut base: ModPath = match first {
            "crate" | "fluxcamp" => Vec::new(),
            "self" => module.clone(),
            "super" => {
                let mut base = module.clone();
                let mut rest = segments;
                while rest.first().is_some_and(|s| s == "super" || s == "self") {
                    if rest[0] == "super" {
                        base.pop();
                    }
                    rest = &rest[1..];
                }
                base.extend(rest.iter().cloned());
                return Some(base);
            }
            _ => {
                let mut child = module.clone();
                child.push(first.to_string());
                if self.modules.contains_key(&child) {
                    module.clone()
                } else {
                    // A name the module imported (a module alias, or an item whose associated
                    // path this is): follow the import.
                    let import = self
                        .modules
                        .get(module)?
                        .imports
                        .iter()
                        .find(|i| !i.glob && i.name == first)?;
                    let target = self.absolute(module, &import.target)?;
                    let mut out = target;
                    out.extend(segments[1..].iter().cloned());
                    return Some(out);
                }
            }
        };
        let skip = usize::from(matches!(first, "crate" | "fluxcamp" | "self"));
        base.extend(segments[skip..].iter().cloned());
        Some(base)
    }

    /// The file defining what `path` (absolute) names, following re-exports; `found` is false
    /// when the last module on the way does not declare the name (an enum variant, say).
    fn resolve(&self, path: &[String], depth: usize) -> Option<(PathBuf, bool)> {
        if depth > 32 {
            return None;
        }
        let mut current: ModPath = Vec::new();
        self.modules.get(&current)?;
        for (i, segment) in path.iter().enumerate() {
            let mut next = current.clone();
            next.push(segment.clone());
            if self.modules.contains_key(&next) {
                current = next;
                continue;
            }
            let module = &self.modules[&current];
            if module.items.contains(segment) {
                return Some((module.file.clone(), true));
            }
            if let Some(import) = module
                .imports
                .iter()
                .find(|i| !i.glob && &i.name == segment)
            {
                let mut target = self.absolute(&current, &import.target)?;
                target.extend(path[i + 1..].iter().cloned());
                return match self.resolve(&target, depth + 1) {
                    Some(found) => Some(found),
                    None => Some((module.file.clone(), false)),
                };
            }
            for import in module.imports.iter().filter(|i| i.glob) {
                if let Some(mut target) = self.absolute(&current, &import.target) {
                    target.extend(path[i..].iter().cloned());
                    if let Some((file, true)) = self.resolve(&target, depth + 1) {
                        return Some((file, true));
                    }
                }
            }
            return Some((module.file.clone(), false));
        }
        Some((self.modules[&current].file.clone(), true))
    }

    /// Every file each file imports from, itself left out.
    fn edges(&self) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
        self.edges_with_paths()
            .into_iter()
            .map(|(from, targets)| (from, targets.into_keys().collect()))
            .collect()
    }

    /// Every file each file imports from, with the paths written that import it.
    fn edges_with_paths(&self) -> BTreeMap<PathBuf, BTreeMap<PathBuf, BTreeSet<String>>> {
        let mut edges: BTreeMap<PathBuf, BTreeMap<PathBuf, BTreeSet<String>>> = BTreeMap::new();
        for (path, module) in &self.modules {
            let entry = edges.entry(module.file.clone()).or_default();
            let written = module
                .imports
                .iter()
                .map(|i| i.target.clone())
                .chain(module.paths.iter().cloned());
            for segments in written {
                let Some(absolute) = self.absolute(path, &segments) else {
                    continue;
                };
                if let Some((file, _)) = self.resolve(&absolute, 0)
                    && file != module.file
                {
                    entry.entry(file).or_default().insert(segments.join("::"));
                }
            }
        }
        edges
    }
}

fn relative(file: &Path) -> String {
    file.strip_prefix(src_dir())
        .unwrap_or(file)
        .display()
        .to_string()
}

/// Strongly connected components of more than one file (Tarjan).
fn circles(edges: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Vec<Vec<PathBuf>> {
    struct State<'a> {
        edges: &'a BTreeMap<PathBuf, BTreeSet<PathBuf>>,
        index: BTreeMap<&'a PathBuf, usize>,
        low: BTreeMap<&'a PathBuf, usize>,
        stack: Vec<&'a PathBuf>,
        on_stack: BTreeSet<&'a PathBuf>,
        next: usize,
        out: Vec<Vec<PathBuf>>,
    }
    fn visit<'a>(s: &mut State<'a>, v: &'a PathBuf) {
        s.index.insert(v, s.next);
        s.low.insert(v, s.next);
        s.next += 1;
        s.stack.push(v);
        s.on_stack.insert(v);
        if let Some(targets) = s.edges.get(v) {
            for w in targets {
                if !s.index.contains_key(w) {
                    visit(s, w);
                    let low = s.low[w].min(s.low[v]);
                    s.low.insert(v, low);
                } else if s.on_stack.contains(w) {
                    let low = s.index[w].min(s.low[v]);
                    s.low.insert(v, low);
                }
            }
        }
        if s.low[v] == s.index[v] {
            let mut component = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on_stack.remove(w);
                component.push(w.clone());
                if w == v {
                    break;
                }
            }
            if component.len() > 1 {
                component.sort();
                s.out.push(component);
            }
        }
    }
    let mut state = State {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in edges.keys() {
        if !state.index.contains_key(v) {
            visit(&mut state, v);
        }
    }
    state.out
}

fn top_module(file: &Path) -> String {
    let path = module_path(file);
    path.first().cloned().unwrap_or_else(|| "lib".into())
}

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|layer| layer.contains(&module))
}

#[test]
fn no_import_circle_between_files() {
    let (tree, _) = read_tree();
    let with_paths = tree.edges_with_paths();
    let edges = tree.edges();
    let found = circles(&edges);
    let mut message = String::new();
    for component in &found {
        message.push_str("circle:\n");
        for a in component {
            for (b, paths) in &with_paths[a] {
                if component.contains(b) {
                    let named: Vec<&str> = paths.iter().map(String::as_str).take(6).collect();
                    message.push_str(&format!(
                        "  {} -> {} ({})\n",
                        relative(a),
                        relative(b),
                        named.join(", ")
                    ));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "{} import circles\n{message}",
        found.len()
    );
}

#[test]
fn every_import_goes_down_the_layers() {
    let (tree, _) = read_tree();
    let mut wrong = Vec::new();
    for (from, targets) in tree.edges() {
        let a = top_module(&from);
        if a == "lib" || a == "main" {
            continue;
        }
        let rank_a = layer_of(&a).unwrap_or_else(|| panic!("module {a} is in no layer"));
        for to in targets {
            let b = top_module(&to);
            if a == b || b == "lib" {
                continue;
            }
            let rank_b = layer_of(&b).unwrap_or_else(|| panic!("module {b} is in no layer"));
            if rank_b <= rank_a {
                wrong.push(format!("{} -> {}", relative(&from), relative(&to)));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "imports against the layer order:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn no_file_over_the_line_limit() {
    let (_, files) = read_tree();
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let lines = std::fs::read_to_string(f).ok()?.lines().count();
            (lines > MAX_FILE_LINES).then(|| format!("{} ({lines} lines)", relative(f)))
        })
        .collect();
    assert!(
        long.is_empty(),
        "files over {MAX_FILE_LINES} lines:\n{}",
        long.join("\n")
    );
}

/// The resolver itself: a child naming its parent's re-export depends on the defining file.
#[test]
fn imports_resolve_through_re_exports() {
    let (tree, _) = read_tree();
    let edges = tree.edges();
    let main = src_dir().join("main.rs");
    assert!(
        edges[&main].contains(&src_dir().join("cli/mod.rs")),
        "main.rs calls cli::main: {:?}",
        edges[&main]
    );
    assert!(
        edges.values().map(BTreeSet::len).sum::<usize>() > 200,
        "the resolver finds the crate's imports"
    );
}
