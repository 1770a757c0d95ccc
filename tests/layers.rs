//! The layers ARCHITECTURE.md states, checked against the module graph:
//! every `.rs` file under `src/` is parsed (syn), placed at its module
//! path by following the `mod` items from `src/lib.rs` and `src/main.rs`,
//! and every path its code names is resolved against that module path:
//! `use` trees (groups expanded, `crate`, `self` and `super` resolved, a
//! name a `use` brought in expanded where a later path starts with it),
//! paths in expressions, types, patterns and attributes, and the paths in
//! macro arguments and `macro_rules!` bodies (read from their tokens);
//! a path through a re-export (`pub use render::Camera;` in another
//! module, or a glob) is followed to what it names. Comments and string
//! literals name nothing. A module a rule covers that names a path the
//! rule bans fails with its file, line and the path.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::{Path, PathBuf};

use proc_macro2::{Spacing, TokenStream, TokenTree};
use syn::visit::{self, Visit};

/// A layer: the modules it covers (and every module under them) and the
/// paths none of them may name (nor any path under those).
struct Rule {
    modules: &'static [&'static str],
    banned: &'static [&'static str],
    why: &'static str,
}

/// The layers of ARCHITECTURE.md's diagram, one rule per layer.
const RULES: &[Rule] = &[
    Rule {
        modules: &["crate::runtime"],
        banned: &["crate::render", "crate::bench", "crate::cli"],
        why: "the runtime is below the renderer, the benchmark and the command line",
    },
    Rule {
        modules: &["crate::render"],
        banned: &["crate::bench", "crate::cli"],
        why: "the renderer is below the benchmark and the command line",
    },
    Rule {
        modules: &[
            "crate::effect",
            "crate::ir",
            "crate::codegen",
            "crate::scene",
            "crate::sort",
        ],
        banned: &[
            "crate::runtime",
            "crate::render",
            "crate::bench",
            "crate::cli",
            "wgpu",
            "std::fs",
            "std::time::Instant",
            "std::time::SystemTime",
        ],
        why: "the compiler is above the GPU layers and opens no file and reads no clock \
              (it runs in a browser, where there is neither)",
    },
];

/// `a::b::c` as its segments.
fn segments(path: &str) -> Vec<String> {
    path.split("::").map(str::to_owned).collect()
}

fn joined(path: &[String]) -> String {
    path.join("::")
}

// ---------------------------------------------------------------------------
// What one file names.

/// A segment of a path as written, with the line it is on.
#[derive(Clone)]
struct Seg {
    name: String,
    line: usize,
}

/// One path a file's code names, as written.
struct Named {
    /// The module the path is written in (inline `mod` items included).
    module: Vec<String>,
    segs: Vec<Seg>,
    /// Written with a leading `::` (an extern crate's path).
    absolute: bool,
    kind: Kind,
}

enum Kind {
    /// A `use` leaf: the name it binds here (none for `as _`).
    Use { binds: Option<String> },
    /// A glob import: what `segs` holds comes into scope.
    Glob,
    /// A path in the code (expression, type, pattern, attribute, macro).
    Code,
}

/// The paths of one parsed file, and its `mod` items.
#[derive(Default)]
struct Collector {
    module: Vec<String>,
    named: Vec<Named>,
    /// Modules the file declares (`mod x;` and `mod x { .. }`), by path.
    children: BTreeSet<Vec<String>>,
    /// Every item the file defines in a module (modules included), by path.
    items: BTreeSet<Vec<String>>,
    /// `mod x;` items: the module it is written in (the file's, or an
    /// inline one in it), its name, its line, and whether it has a `#[path]`.
    out_of_line: Vec<(Vec<String>, String, usize, bool)>,
}

fn line_of(span: proc_macro2::Span) -> usize {
    span.start().line
}

fn seg(ident: &proc_macro2::Ident) -> Seg {
    let name = ident.to_string();
    let name = name.strip_prefix("r#").map(str::to_owned).unwrap_or(name);
    Seg {
        name,
        line: line_of(ident.span()),
    }
}

impl Collector {
    fn new(module: Vec<String>) -> Self {
        Collector {
            module,
            ..Default::default()
        }
    }

    fn push(&mut self, segs: Vec<Seg>, absolute: bool, kind: Kind) {
        if segs.is_empty() {
            return;
        }
        self.named.push(Named {
            module: self.module.clone(),
            segs,
            absolute,
            kind,
        });
    }

    /// The leaves of a `use` tree, `prefix` the segments above `tree`.
    fn use_tree(&mut self, prefix: &[Seg], tree: &syn::UseTree, absolute: bool) {
        let mut path = prefix.to_vec();
        match tree {
            syn::UseTree::Path(p) => {
                path.push(seg(&p.ident));
                self.use_tree(&path, &p.tree, absolute);
            }
            syn::UseTree::Name(n) => {
                if n.ident != "self" {
                    path.push(seg(&n.ident));
                }
                let binds = path.last().map(|s| s.name.clone());
                self.push(path, absolute, Kind::Use { binds });
            }
            syn::UseTree::Rename(r) => {
                if r.ident != "self" {
                    path.push(seg(&r.ident));
                }
                let binds = (r.rename != "_").then(|| r.rename.to_string());
                self.push(path, absolute, Kind::Use { binds });
            }
            syn::UseTree::Glob(_) => self.push(path, absolute, Kind::Glob),
            syn::UseTree::Group(g) => {
                for item in &g.items {
                    self.use_tree(prefix, item, absolute);
                }
            }
        }
    }

    /// The paths in a macro's tokens: runs of `a::b::c` (and `$crate::..`),
    /// not a field or method after `.`, not a `$name` metavariable, not a
    /// lifetime. String literals are literal tokens, so name nothing.
    fn tokens(&mut self, tokens: TokenStream) {
        let tokens: Vec<TokenTree> = tokens.into_iter().collect();
        let punct = |i: usize, c: char| is_punct(tokens.get(i), c).is_some();
        let path_sep =
            |i: usize| is_punct(tokens.get(i), ':') == Some(Spacing::Joint) && punct(i + 1, ':');
        let mut i = 0;
        while i < tokens.len() {
            match &tokens[i] {
                TokenTree::Group(g) => {
                    self.tokens(g.stream());
                    i += 1;
                }
                TokenTree::Ident(first) => {
                    let after = |c| i > 0 && punct(i - 1, c);
                    let field = after('.') && !(i > 1 && punct(i - 2, '.'));
                    let dollar = after('$');
                    let skip = field || after('\'') || (dollar && *first != "crate");
                    let absolute = i > 1 && path_sep(i - 2) && !dollar;
                    let mut segs = vec![seg(first)];
                    let mut j = i + 1;
                    while path_sep(j) {
                        match tokens.get(j + 2) {
                            Some(TokenTree::Ident(next)) => {
                                segs.push(seg(next));
                                j += 3;
                            }
                            _ => break,
                        }
                    }
                    if !skip {
                        self.push(segs, absolute, Kind::Code);
                    }
                    i = j;
                }
                _ => i += 1,
            }
        }
    }
}

/// The spacing of `token` if it is the punctuation `c`.
fn is_punct(token: Option<&TokenTree>, c: char) -> Option<Spacing> {
    match token {
        Some(TokenTree::Punct(p)) if p.as_char() == c => Some(p.spacing()),
        _ => None,
    }
}

impl<'ast> Visit<'ast> for Collector {
    fn visit_item(&mut self, item: &'ast syn::Item) {
        let ident = match item {
            syn::Item::Const(i) => Some(&i.ident),
            syn::Item::Enum(i) => Some(&i.ident),
            syn::Item::Fn(i) => Some(&i.sig.ident),
            syn::Item::Macro(i) => i.ident.as_ref(),
            syn::Item::Mod(i) => Some(&i.ident),
            syn::Item::Static(i) => Some(&i.ident),
            syn::Item::Struct(i) => Some(&i.ident),
            syn::Item::Trait(i) => Some(&i.ident),
            syn::Item::TraitAlias(i) => Some(&i.ident),
            syn::Item::Type(i) => Some(&i.ident),
            syn::Item::Union(i) => Some(&i.ident),
            _ => None,
        };
        if let Some(ident) = ident {
            let mut path = self.module.clone();
            path.push(seg(ident).name);
            self.items.insert(path);
        }
        visit::visit_item(self, item);
    }

    fn visit_item_mod(&mut self, m: &'ast syn::ItemMod) {
        let name = m.ident.to_string();
        let mut child = self.module.clone();
        child.push(name.clone());
        self.children.insert(child);
        if m.content.is_some() {
            self.module.push(name);
            visit::visit_item_mod(self, m);
            self.module.pop();
        } else {
            let path_attr = m.attrs.iter().any(|a| a.path().is_ident("path"));
            let line = line_of(m.ident.span());
            self.out_of_line
                .push((self.module.clone(), name, line, path_attr));
            visit::visit_item_mod(self, m);
        }
    }

    fn visit_item_use(&mut self, u: &'ast syn::ItemUse) {
        self.use_tree(&[], &u.tree, u.leading_colon.is_some());
        visit::visit_item_use(self, u);
    }

    fn visit_item_extern_crate(&mut self, e: &'ast syn::ItemExternCrate) {
        let binds = match &e.rename {
            Some((_, r)) if r == "_" => None,
            Some((_, r)) => Some(r.to_string()),
            None => Some(e.ident.to_string()),
        };
        self.push(vec![seg(&e.ident)], true, Kind::Use { binds });
        visit::visit_item_extern_crate(self, e);
    }

    fn visit_path(&mut self, p: &'ast syn::Path) {
        let segs = p.segments.iter().map(|s| seg(&s.ident)).collect();
        self.push(segs, p.leading_colon.is_some(), Kind::Code);
        visit::visit_path(self, p);
    }

    fn visit_macro(&mut self, m: &'ast syn::Macro) {
        visit::visit_macro(self, m);
        self.tokens(m.tokens.clone());
    }

    fn visit_meta_list(&mut self, m: &'ast syn::MetaList) {
        visit::visit_meta_list(self, m);
        self.tokens(m.tokens.clone());
    }
}

// ---------------------------------------------------------------------------
// Resolution and the rules.

/// How many `use` bindings one path is expanded through (`use a::b;
/// use b::c; c::d`), at most.
const MAX_DEPTH: usize = 8;

/// A parsed file: the paths it names and the modules it declares.
struct Parsed {
    collector: Collector,
    /// The `use` leaves (in `collector.named`) that bind each name:
    /// `use std::time;` binds `time` (to `std::time`).
    bound: BTreeMap<String, Vec<usize>>,
}

impl Parsed {
    fn new(module: Vec<String>, source: &str) -> syn::Result<Parsed> {
        let file = syn::parse_file(source)?;
        let mut collector = Collector::new(module);
        collector.visit_file(&file);
        let mut bound: BTreeMap<String, Vec<_>> = BTreeMap::new();
        for (i, n) in collector.named.iter().enumerate() {
            if let Kind::Use { binds: Some(name) } = &n.kind {
                bound.entry(name.clone()).or_default().push(i);
            }
        }
        Ok(Parsed { collector, bound })
    }

    /// What a path written in `module` stands for: `crate`, `self` and
    /// `super` resolved, a name the file binds with `use` (in `module`,
    /// else anywhere in the file) or a module it declares expanded; anything
    /// else (an extern crate, `std`, a local name) as written. A name bound
    /// in several modules of the file gives each of them.
    fn resolve(&self, module: &[String], segs: &[String], absolute: bool) -> Vec<Vec<String>> {
        self.resolve_depth(module, segs, absolute, 0)
    }

    fn resolve_depth(
        &self,
        module: &[String],
        segs: &[String],
        absolute: bool,
        depth: usize,
    ) -> Vec<Vec<String>> {
        let Some((first, rest)) = segs.split_first() else {
            return vec![];
        };
        let with = |base: &[String]| {
            let mut p = base.to_vec();
            p.extend_from_slice(rest);
            p
        };
        if absolute {
            return vec![segs.to_vec()];
        }
        match first.as_str() {
            // `snowdrift::` is the library as the binary (and a doctest)
            // names it.
            "crate" | "snowdrift" => return vec![with(&["crate".to_owned()])],
            "self" => return vec![with(module)],
            "super" => {
                let mut base = module.to_vec();
                let mut rest = segs;
                while let Some(("super", tail)) = rest.split_first().map(|(s, t)| (s.as_str(), t)) {
                    if base.len() > 1 {
                        base.pop();
                    }
                    rest = tail;
                }
                base.extend_from_slice(rest);
                return vec![base];
            }
            _ => {}
        }
        let mut child = module.to_vec();
        child.push(first.clone());
        if self.collector.children.contains(&child) {
            let mut p = module.to_vec();
            p.extend_from_slice(segs);
            return vec![p];
        }
        if depth < MAX_DEPTH
            && let Some(binds) = self.bound.get(first)
        {
            let binds: Vec<&Named> = binds.iter().map(|&i| &self.collector.named[i]).collect();
            let here: Vec<&Named> = binds
                .iter()
                .copied()
                .filter(|n| n.module == module)
                .collect();
            let binds = if here.is_empty() { binds } else { here };
            let mut out = Vec::new();
            for n in binds {
                let target: Vec<String> = n.segs.iter().map(|s| s.name.clone()).collect();
                // `use serde;` binds `serde` to what `serde` is without it.
                let depth = if target == segs[..1] {
                    MAX_DEPTH
                } else {
                    depth + 1
                };
                for t in self.resolve_depth(&n.module, &target, n.absolute, depth) {
                    out.push(with(&t));
                }
            }
            if !out.is_empty() {
                return out;
            }
        }
        vec![segs.to_vec()]
    }
}

/// A path a rule bans, named where the rule applies.
#[derive(Debug, PartialEq)]
struct Breach {
    file: String,
    line: usize,
    module: String,
    written: String,
    resolved: String,
    banned: &'static str,
    why: &'static str,
}

impl fmt::Display for Breach {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}: {} names `{}`",
            self.file, self.line, self.module, self.resolved
        )?;
        if self.written != self.resolved {
            write!(f, " (written `{}`)", self.written)?;
        }
        write!(f, ", under `{}`: {}", self.banned, self.why)
    }
}

/// What the crate's `use` items bind, by the path they bind it at:
/// `pub use render::Camera;` in `src/lib.rs` makes `crate::Camera` stand for
/// `crate::render::Camera`, `pub use draw::*;` in `crate::ir` makes
/// `crate::ir::X` stand (maybe) for `crate::ir::draw::X`.
/// A glob only binds what the module neither defines nor imports by name.
#[derive(Default)]
struct Exports {
    named: BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
    globs: BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
    defined: BTreeSet<Vec<String>>,
}

impl Exports {
    fn new(files: &[Source]) -> Exports {
        let mut e = Exports::default();
        for f in files {
            e.defined.extend(f.parsed.collector.items.iter().cloned());
            for n in &f.parsed.collector.named {
                let written: Vec<String> = n.segs.iter().map(|s| s.name.clone()).collect();
                let (map, key) = match &n.kind {
                    Kind::Use { binds: Some(name) } => {
                        let mut key = n.module.clone();
                        key.push(name.clone());
                        (&mut e.named, key)
                    }
                    Kind::Glob => (&mut e.globs, n.module.clone()),
                    _ => continue,
                };
                let targets = f.parsed.resolve(&n.module, &written, n.absolute);
                map.entry(key).or_default().extend(targets);
            }
        }
        e.defined.extend(e.named.keys().cloned());
        e
    }

    /// `path` and every path it may stand for through the bindings.
    fn expand(&self, path: Vec<String>, out: &mut Vec<Vec<String>>, depth: usize) {
        if depth > MAX_DEPTH || out.contains(&path) {
            return;
        }
        out.push(path.clone());
        for k in 1..=path.len() {
            let (head, tail) = path.split_at(k);
            let by_glob = k < path.len() && !self.defined.contains(&path[..=k]);
            let maps = [(&self.named, k >= 2), (&self.globs, by_glob)];
            for (map, applies) in maps {
                for target in map.get(head).filter(|_| applies).into_iter().flatten() {
                    let mut p = target.clone();
                    // A glob's target is a prefix: the name follows it.
                    p.extend_from_slice(tail);
                    self.expand(p, out, depth + 1);
                }
            }
        }
    }
}

fn starts_with(path: &[String], prefix: &[String]) -> bool {
    path.len() >= prefix.len() && path[..prefix.len()] == *prefix
}

/// The breaches of the crate made of `files`.
fn breaches_of(files: &[Source]) -> Vec<Breach> {
    let exports = Exports::new(files);
    let mut found = Vec::new();
    for f in files {
        for n in &f.parsed.collector.named {
            let rules: Vec<&Rule> = RULES
                .iter()
                .filter(|r| {
                    r.modules
                        .iter()
                        .any(|m| starts_with(&n.module, &segments(m)))
                })
                .collect();
            if rules.is_empty() {
                continue;
            }
            let written: Vec<String> = n.segs.iter().map(|s| s.name.clone()).collect();
            let glob = matches!(n.kind, Kind::Glob);
            // What it resolves to first, then what that may stand for.
            let mut candidates = Vec::new();
            for resolved in f.parsed.resolve(&n.module, &written, n.absolute) {
                exports.expand(resolved, &mut candidates, 0);
            }
            for rule in &rules {
                for banned in rule.banned {
                    let b = segments(banned);
                    // A glob of `std::time` brings `Instant` in, of `crate`
                    // the module `render`.
                    let hit = candidates
                        .iter()
                        .find(|c| starts_with(c, &b) || (glob && starts_with(&b, c)));
                    if let Some(resolved) = hit {
                        let glob = if glob { "::*" } else { "" };
                        found.push(Breach {
                            file: f.file.clone(),
                            line: match n.kind {
                                // A `use` leaf: where the name it brings in is.
                                Kind::Use { .. } | Kind::Glob => n.segs.last(),
                                // A path in the code: where it starts.
                                Kind::Code => n.segs.first(),
                            }
                            .expect("a segment")
                            .line,
                            module: joined(&n.module),
                            written: format!("{}{glob}", joined(&written)),
                            resolved: format!("{}{glob}", joined(resolved)),
                            banned,
                            why: rule.why,
                        });
                    }
                }
            }
        }
    }
    found
}

/// The breaches of a crate of source texts: (file, module, text).
fn breaches(files: &[(&str, &str, &str)]) -> Vec<Breach> {
    let files: Vec<Source> = files
        .iter()
        .map(|&(file, module, text)| Source {
            file: file.to_owned(),
            module: segments(module),
            parsed: Parsed::new(segments(module), text).unwrap_or_else(|e| panic!("{file}: {e}")),
        })
        .collect();
    breaches_of(&files)
}

// ---------------------------------------------------------------------------
// The crate's files.

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `src/a/b.rs` or `src/a/b/mod.rs` as `crate::a::b`; `src/lib.rs` and
/// `src/main.rs` (the binary's root) as `crate`.
fn module_of_file(rel: &Path) -> Vec<String> {
    let rel = rel.strip_prefix("src").expect("under src/");
    let mut module = vec!["crate".to_owned()];
    let parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let (last, dirs) = parts.split_last().expect("a file");
    module.extend(dirs.iter().cloned());
    let stem = last.strip_suffix(".rs").expect(".rs");
    if !(matches!(stem, "mod") || (dirs.is_empty() && matches!(stem, "lib" | "main"))) {
        module.push(stem.to_owned());
    }
    module
}

/// A file of the crate: its path under the root, module path and text.
struct Source {
    file: String,
    module: Vec<String>,
    parsed: Parsed,
}

/// Every file of the library and the binary, reached by their `mod` items
/// from `src/lib.rs` and `src/main.rs`. Panics on a `#[path]`, a `mod`
/// with no file, a file two `mod` items reach, or a file under `src/` none
/// reaches: then the module paths here would not be the compiler's.
fn crate_sources() -> Vec<Source> {
    let root = root();
    let mut todo = vec![PathBuf::from("src/lib.rs"), PathBuf::from("src/main.rs")];
    let mut seen = BTreeMap::new();
    while let Some(rel) = todo.pop() {
        let text = std::fs::read_to_string(root.join(&rel))
            .unwrap_or_else(|e| panic!("{}: {e}", rel.display()));
        let module = module_of_file(&rel);
        let parsed =
            Parsed::new(module.clone(), &text).unwrap_or_else(|e| panic!("{}: {e}", rel.display()));
        let name = rel.file_name().expect("a file name").to_string_lossy();
        let dir = if matches!(name.as_ref(), "lib.rs" | "main.rs" | "mod.rs") {
            rel.parent().expect("a directory").to_path_buf()
        } else {
            rel.with_extension("")
        };
        for (inline, child, line, path_attr) in &parsed.collector.out_of_line {
            assert!(
                !path_attr,
                "{}:{line}: `mod {child}` has a #[path] (module paths here follow file names)",
                rel.display()
            );
            let mut base = dir.clone();
            base.extend(&inline[module.len()..]);
            let candidates = [
                base.join(format!("{child}.rs")),
                base.join(child).join("mod.rs"),
            ];
            let found: Vec<_> = candidates
                .iter()
                .filter(|c| root.join(c).is_file())
                .collect();
            assert!(
                found.len() == 1,
                "{}:{line}: `mod {child}` has {} files of {candidates:?}",
                rel.display(),
                found.len()
            );
            let mut expected = inline.clone();
            expected.push(child.clone());
            assert_eq!(module_of_file(found[0]), expected, "{}", found[0].display());
            todo.push(found[0].clone());
        }
        let file = rel.display().to_string();
        let source = Source {
            file: file.clone(),
            module,
            parsed,
        };
        assert!(
            seen.insert(file.clone(), source).is_none(),
            "{file} reached twice"
        );
    }
    let mut on_disk = Vec::new();
    fn walk(dir: &Path, rel: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let name = e.expect("entry").file_name();
            let (path, rel) = (dir.join(&name), rel.join(&name));
            if path.is_dir() {
                walk(&path, &rel, out);
            } else if path.extension().is_some_and(|x| x == "rs") {
                out.push(rel.display().to_string());
            }
        }
    }
    walk(&root.join("src"), Path::new("src"), &mut on_disk);
    let unreached: Vec<_> = on_disk.iter().filter(|f| !seen.contains_key(*f)).collect();
    assert!(unreached.is_empty(), "no `mod` item reaches {unreached:?}");
    seen.into_values().collect()
}

// ---------------------------------------------------------------------------
// The checks.

#[test]
fn the_layers_hold_in_the_module_graph() {
    let sources = crate_sources();
    // A rule naming a module the crate no longer has would hold trivially.
    let modules: BTreeSet<String> = sources.iter().map(|s| joined(&s.module)).collect();
    for rule in RULES {
        for m in rule.modules.iter().chain(rule.banned) {
            assert!(
                !m.starts_with("crate::") || modules.contains(*m),
                "the rules name {m}, which is no module of the crate"
            );
        }
    }
    let found: Vec<String> = breaches_of(&sources)
        .iter()
        .map(|b| b.to_string())
        .collect();
    assert!(
        found.is_empty(),
        "{} breaches:\n{}",
        found.len(),
        found.join("\n")
    );
}

#[test]
fn the_graph_has_the_edges_the_layers_use() {
    // The check above passes on a graph with no edges too: the edges the
    // layers are built of are in it.
    let mut edges = BTreeSet::new();
    for s in crate_sources() {
        for n in &s.parsed.collector.named {
            let written: Vec<String> = n.segs.iter().map(|s| s.name.clone()).collect();
            for to in s.parsed.resolve(&n.module, &written, n.absolute) {
                if to.len() >= 2 && to[0] == "crate" && s.module.len() >= 2 {
                    edges.insert((s.module[1].clone(), to[1].clone()));
                }
            }
        }
    }
    for (from, to) in [
        ("ir", "effect"),
        ("codegen", "ir"),
        ("runtime", "codegen"),
        ("render", "runtime"),
        ("bench", "render"),
        ("cli", "runtime"),
    ] {
        assert!(
            edges.contains(&(from.to_owned(), to.to_owned())),
            "no edge crate::{from} -> crate::{to} in {edges:?}"
        );
    }
}

/// The breaches in `source` at `module`, as (line, resolved path).
fn found(module: &str, source: &str) -> Vec<(usize, String)> {
    breaches(&[("synthetic.rs", module, source)])
        .into_iter()
        .map(|b| (b.line, b.resolved))
        .collect()
}

#[test]
fn a_use_group_over_lines_is_seen() {
    let source = "use crate::{\n    diag::Span,\n    render::Camera,\n};\n";
    assert_eq!(
        found("crate::runtime::step", source),
        [(3, "crate::render::Camera".to_owned())]
    );
    let source = "use crate::{bench::{self, Table}, cli};\n";
    assert_eq!(
        found("crate::render::gpu", source),
        [
            (1, "crate::bench".to_owned()),
            (1, "crate::bench::Table".to_owned()),
            (1, "crate::cli".to_owned()),
        ]
    );
}

#[test]
fn super_and_self_are_resolved() {
    let source = "fn f() { let _ = super::super::super::render::Camera::new(); }\n";
    assert_eq!(
        found("crate::runtime::bake::lookup", source),
        [(1, "crate::render::Camera::new".to_owned())]
    );
    // Two `super`s from there are `crate::runtime`: its own `render`.
    let source = "fn f() { let _ = super::super::render::Camera::new(); }\n";
    assert_eq!(found("crate::runtime::bake::lookup", source), []);
    let source = "use super::super::render;\nuse self::inner::X;\nmod inner {}\n";
    assert_eq!(
        found("crate::runtime::bake", source),
        [(1, "crate::render".to_owned())]
    );
    // `super` from a file's inline module.
    let source = "mod tests {\n    use super::super::bench::Table;\n}\n";
    assert_eq!(
        found("crate::render", source),
        [(2, "crate::bench::Table".to_owned())]
    );
}

#[test]
fn a_path_split_over_lines_is_seen() {
    let source = "fn f() {\n    let c = crate::\n        render::Camera::default();\n}\n";
    assert_eq!(
        found("crate::runtime::executor", source),
        [(2, "crate::render::Camera::default".to_owned())]
    );
    // In a type, a generic argument, a macro's arguments.
    let source =
        "fn f(_: Vec<crate::bench::Table>) {\n    println!(\"{:?}\", crate::cli::main());\n}\n";
    assert_eq!(
        found("crate::render::view", source),
        [
            (1, "crate::bench::Table".to_owned()),
            (2, "crate::cli::main".to_owned()),
        ]
    );
}

#[test]
fn the_compiler_opening_a_file_reading_a_clock_or_naming_wgpu_is_seen() {
    let source = "use std::{fs, time::Instant};\n";
    assert_eq!(
        found("crate::ir::lower", source),
        [
            (1, "std::fs".to_owned()),
            (1, "std::time::Instant".to_owned()),
        ]
    );
    let source = "use std::time;\n\
                  fn f() {\n\
                  \x20   let _ = std::time::SystemTime::now();\n\
                  \x20   let _ = time::Instant::now();\n\
                  \x20   let _: Option<::wgpu::Device> = None;\n\
                  \x20   let _ = format!(\"{:?}\", ::std::fs::read(\"x\"));\n\
                  }\n";
    assert_eq!(
        found("crate::codegen::wgsl", source),
        [
            (3, "std::time::SystemTime::now".to_owned()),
            (4, "std::time::Instant::now".to_owned()),
            (5, "wgpu::Device".to_owned()),
            (6, "std::fs::read".to_owned()),
        ]
    );
    // A glob brings `Instant` in; `Duration` alone is fine.
    let source = "use std::time::*;\nuse std::time::Duration;\n";
    assert_eq!(
        found("crate::sort", source),
        [
            (1, "std::time::*".to_owned()),
            (1, "std::time::*".to_owned()),
        ]
    );
    // A renamed import, and one through a name a `use` bound.
    let source =
        "use crate::runtime as rt;\nuse rt::Gpu;\nuse wgpu as gpu;\nfn f(_: gpu::Device) {}\n";
    assert_eq!(
        found("crate::scene::camera", source),
        [
            (1, "crate::runtime".to_owned()),
            (2, "crate::runtime::Gpu".to_owned()),
            (3, "wgpu".to_owned()),
            (4, "wgpu::Device".to_owned()),
        ]
    );
}

#[test]
fn comments_strings_and_other_layers_name_nothing() {
    let source = "//! Drawn by `crate::render`.\n\
                  // use crate::render::Camera;\n\
                  /* crate::render::Camera */\n\
                  /// See [`crate::render::Camera`].\n\
                  const NAME: &str = \"crate::render::Camera\";\n\
                  fn f() { println!(\"crate::render {}\", r#\"std::fs\"#); }\n";
    assert_eq!(found("crate::runtime", source), []);
    assert_eq!(
        found(
            "crate::effect",
            source.replace("render", "runtime").as_str()
        ),
        []
    );
    // A module of its own named `render` is not the renderer.
    let source = "mod render;\nuse render::Pass;\nfn f() { self::render::g(); }\n";
    assert_eq!(found("crate::codegen::wgsl::passes", source), []);
    // Outside the layers a rule covers, anything goes.
    let source = "use crate::render::Camera;\nuse std::{fs, time::Instant};\n";
    assert_eq!(found("crate::cli::run", source), []);
    assert_eq!(found("crate::bench", source), []);
    // The renderer may name the runtime, the runtime the compiler.
    assert_eq!(found("crate::render", "use crate::runtime::Gpu;\n"), []);
    assert_eq!(
        found("crate::runtime", "use crate::{codegen, ir::Effect};\n"),
        []
    );
}

#[test]
fn a_breach_names_its_file_line_and_path() {
    let b = breaches(&[(
        "src/runtime/step.rs",
        "crate::runtime::step",
        "use super::{\n    super::render::Camera,\n};\n",
    )]);
    assert_eq!(b.len(), 1, "{b:?}");
    assert_eq!(
        b[0].to_string(),
        "src/runtime/step.rs:2: crate::runtime::step names `crate::render::Camera` \
         (written `super::super::render::Camera`), under `crate::render`: \
         the runtime is below the renderer, the benchmark and the command line"
    );
}

#[test]
fn a_re_export_is_followed_to_what_it_names() {
    // `crate::Camera` is the renderer's camera when the crate root
    // re-exports it, by name or by glob; `crate::Compiled` is codegen's.
    let lib = "pub mod render;\npub mod runtime;\npub use codegen::Compiled;\n";
    let runtime = "use crate::Compiled;\nfn f(_: crate::Camera) {}\n";
    let named = format!("{lib}pub use render::Camera;\n");
    let globbed = format!("{lib}pub use render::*;\n");
    for lib in [named.as_str(), globbed.as_str()] {
        let found: Vec<(usize, String)> = breaches(&[
            ("src/lib.rs", "crate", lib),
            ("src/runtime/mod.rs", "crate::runtime", runtime),
        ])
        .into_iter()
        .map(|b| (b.line, b.resolved))
        .collect();
        assert_eq!(found, [(2, "crate::render::Camera".to_owned())], "{lib}");
    }
    let found = breaches(&[
        ("src/lib.rs", "crate", lib),
        ("src/runtime/mod.rs", "crate::runtime", runtime),
    ]);
    assert_eq!(found, []);
}
