//! The layout of `src/` (issue 18, docs/design.md §1): no source file over
//! 600 lines, and no import loop, neither between top-level modules nor
//! between the files (and subfolders) of one folder.
//!
//! Every `src/**/*.rs` is read as text: comments and string literals are
//! dropped, then every `use` tree and every path in code that starts with
//! `crate::`, `super::` or `self::` is resolved to the file that defines
//! what it names. A name a `mod.rs` (or `lib.rs`) only re-exports with
//! `pub use child::Name` resolves on to the child's file, so that a child
//! using its parent's re-export is not counted as using the parent. Each
//! edge file → file then counts in every folder that holds both ends, as an
//! edge between the folder's entries (files and subfolders) holding them;
//! the entries of `src/` are the top-level modules. A cycle is a strongly
//! connected component of more than one entry.
//!
//! Declaring a module (`mod x;`) is not an edge. `src/main.rs` (the binary,
//! whose `crate::` is itself) is checked for its length only.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// The longest a source file may be.
const MAX_LINES: usize = 600;

/// Folders whose cycles are known and being removed (any cycle among the
/// folder's own entries is let through). The lead empties this list; an
/// entry whose folder has no cycle left fails the test, so that it goes.
const KNOWN_CYCLES: &[&str] = &[];

/// Files known to be too long and being split; the same rules as
/// [`KNOWN_CYCLES`].
const KNOWN_LONG: &[&str] = &[];

#[path = "layout/lex.rs"]
mod lex;
use lex::{lex, use_tree, Tok};

/// What one file says about modules.
#[derive(Debug, Default)]
struct FileFacts {
    /// Absolute module paths (with item names) the file refers to, each
    /// with the module the reference was made from (inline modules
    /// included) and whether it was a `use`.
    refs: Vec<(Vec<String>, Vec<String>)>,
    /// `pub use` re-exports: bound name → path, relative to the file's
    /// module as written.
    reexports: Vec<(String, Vec<String>)>,
    /// `#[path = "x.rs"] mod name;`: (x.rs, name).
    path_mods: Vec<(String, String)>,
}

/// Reads the tokens of a file whose module path is `module`.
fn facts(t: &[Tok], module: &[String]) -> FileFacts {
    let mut f = FileFacts::default();
    // Stack of (brace depth at open, inline module name).
    let mut inline: Vec<(usize, String)> = Vec::new();
    let mut depth = 0usize;
    let mut pending_path: Option<String> = None;
    let current = |inline: &[(usize, String)]| {
        let mut m = module.to_vec();
        m.extend(inline.iter().map(|(_, n)| n.clone()));
        m
    };
    let mut i = 0;
    while i < t.len() {
        match &t[i] {
            Tok::Punct('{') => {
                depth += 1;
                i += 1;
            }
            Tok::Punct('}') => {
                depth = depth.saturating_sub(1);
                if inline.last().is_some_and(|(d, _)| *d == depth) {
                    inline.pop();
                }
                i += 1;
            }
            Tok::Punct('#') if t.get(i + 1) == Some(&Tok::Punct('[')) => {
                if let (Some(Tok::Ident(p)), Some(Tok::Punct('=')), Some(Tok::Str(s))) =
                    (t.get(i + 2), t.get(i + 3), t.get(i + 4))
                {
                    if p == "path" {
                        pending_path = Some(s.clone());
                    }
                }
                i += 2;
            }
            Tok::Ident(k) if k == "mod" => {
                if let Some(Tok::Ident(name)) = t.get(i + 1) {
                    match t.get(i + 2) {
                        Some(Tok::Punct('{')) => {
                            inline.push((depth, name.clone()));
                            depth += 1;
                            i += 3;
                            continue;
                        }
                        Some(Tok::Punct(';')) => {
                            if let Some(p) = pending_path.take() {
                                f.path_mods.push((p, name.clone()));
                            }
                        }
                        _ => {}
                    }
                }
                i += 1;
            }
            Tok::Ident(k) if k == "use" => {
                let public =
                    i > 0 && (t[i - 1] == Tok::Ident("pub".into()) || t[i - 1] == Tok::Punct(')'));
                i += 1;
                let mut paths = Vec::new();
                use_tree(t, &mut i, Vec::new(), &mut paths);
                let here = current(&inline);
                for p in paths {
                    // A re-export is a way through, not a use: whoever
                    // names it gets the edge to the defining file.
                    if public && inline.is_empty() && p.name != "*" {
                        f.reexports.push((p.name.clone(), p.segs.clone()));
                    } else {
                        f.refs.push((here.clone(), p.segs));
                    }
                }
            }
            Tok::Ident(k)
                if (k == "crate" || k == "super" || k == "self")
                    && t.get(i + 1) == Some(&Tok::Path)
                    && (i == 0 || t[i - 1] != Tok::Path) =>
            {
                let mut segs = Vec::new();
                while let Some(Tok::Ident(s)) = t.get(i) {
                    segs.push(s.clone());
                    if t.get(i + 1) != Some(&Tok::Path) {
                        i += 1;
                        break;
                    }
                    i += 2;
                }
                f.refs.push((current(&inline), segs));
            }
            _ => i += 1,
        }
    }
    f
}

/// `segs` as written in module `here`, made absolute; `None` for paths
/// outside the crate (std, dependencies, local names).
fn absolute(here: &[String], segs: &[String]) -> Option<Vec<String>> {
    let mut base = match segs.first().map(String::as_str) {
        Some("crate") => Vec::new(),
        Some("self") | Some("super") => here.to_vec(),
        _ => return None,
    };
    let mut rest = &segs[1..];
    if segs[0] == "super" {
        base.pop()?;
    }
    while rest.first().map(String::as_str) == Some("super") {
        base.pop()?;
        rest = &rest[1..];
    }
    base.extend(rest.iter().cloned());
    Some(base)
}

/// A source file: where it is and what module it is.
struct Source {
    /// Path relative to `src/`, with `/`.
    rel: String,
    module: Vec<String>,
    facts: FileFacts,
    lines: usize,
}

/// Every `.rs` file below `dir`, sorted.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The module path a file has by its place in the tree.
fn module_of(rel: &str) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .trim_end_matches(".rs")
        .split('/')
        .map(String::from)
        .collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib")) {
        parts.pop();
    }
    parts
}

/// Reads `src/`: every file with its module (`#[path]` modules moved to
/// where they are declared).
fn read_sources(src: &Path) -> Vec<Source> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut out: Vec<Source> = files
        .iter()
        .map(|p| {
            let text = fs::read_to_string(p).unwrap();
            let rel = p
                .strip_prefix(src)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            let module = module_of(&rel);
            Source {
                facts: facts(&lex(&text), &module),
                lines: text.lines().count(),
                module,
                rel,
            }
        })
        .collect();
    // `#[path]` modules: the file's module is the declaring module's child.
    let mut moved = BTreeMap::new();
    for s in &out {
        let dir = match s.rel.rfind('/') {
            Some(k) => &s.rel[..k + 1],
            None => "",
        };
        for (p, name) in &s.facts.path_mods {
            let mut m = s.module.clone();
            m.push(name.clone());
            moved.insert(format!("{dir}{p}"), m);
        }
    }
    for s in &mut out {
        if let Some(m) = moved.get(&s.rel) {
            s.module = m.clone();
            let text = fs::read_to_string(src.join(&s.rel)).unwrap();
            s.facts = facts(&lex(&text), m);
        }
    }
    out
}

/// Edges between files (indices into `sources`), each with one example
/// of the path that makes it.
fn file_edges(sources: &[Source]) -> BTreeMap<(usize, usize), String> {
    let by_module: BTreeMap<&[String], usize> = sources
        .iter()
        .enumerate()
        .filter(|(_, s)| s.rel != "main.rs")
        .map(|(i, s)| (s.module.as_slice(), i))
        .collect();
    // The file defining what `path` names, following `pub use` re-exports.
    let resolve = |path: &[String]| -> Option<usize> {
        let mut path = path.to_vec();
        for _ in 0..8 {
            let k = (0..=path.len())
                .rev()
                .find(|&k| by_module.contains_key(&path[..k]))?;
            let file = by_module[&path[..k]];
            let Some(name) = path.get(k) else {
                return Some(file);
            };
            let s = &sources[file];
            let Some((_, target)) = s.facts.reexports.iter().find(|(n, _)| n == name) else {
                return Some(file);
            };
            // A re-export is written relative to its file's module.
            let next = match target.first().map(String::as_str) {
                Some("crate" | "self" | "super") => absolute(&s.module, target)?,
                _ => {
                    let mut m = s.module.clone();
                    m.extend(target.iter().cloned());
                    m
                }
            };
            if by_module.get(next.as_slice()) == Some(&file) || next == path {
                return Some(file);
            }
            let mut rest = next;
            rest.extend(path[k + 1..].iter().cloned());
            path = rest;
        }
        None
    };
    let mut edges = BTreeMap::new();
    for (i, s) in sources.iter().enumerate() {
        if s.rel == "main.rs" {
            continue;
        }
        let own_child = |segs: &[String]| {
            // `pub use child::X` in a mod.rs: written without crate/self.
            segs.first().is_some_and(|c| {
                let mut m = s.module.clone();
                m.push(c.clone());
                by_module.contains_key(m.as_slice())
            })
        };
        for (here, segs) in &s.facts.refs {
            let abs = match absolute(here, segs) {
                Some(a) => a,
                None if own_child(segs) && here == &s.module => {
                    let mut m = s.module.clone();
                    m.extend(segs.iter().cloned());
                    m
                }
                None => continue,
            };
            if let Some(j) = resolve(&abs) {
                if j != i {
                    edges.entry((i, j)).or_insert_with(|| segs.join("::"));
                }
            }
        }
    }
    edges
}

/// The strongly connected components of more than one node (Tarjan), each
/// sorted, in sorted order.
fn cycles(nodes: usize, edges: &BTreeSet<(usize, usize)>) -> Vec<Vec<usize>> {
    struct Tarjan<'a> {
        adj: Vec<Vec<usize>>,
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on_stack: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        out: &'a mut Vec<Vec<usize>>,
    }
    impl Tarjan<'_> {
        fn visit(&mut self, v: usize) {
            self.index[v] = Some(self.next);
            self.low[v] = self.next;
            self.next += 1;
            self.stack.push(v);
            self.on_stack[v] = true;
            for k in 0..self.adj[v].len() {
                let w = self.adj[v][k];
                match self.index[w] {
                    None => {
                        self.visit(w);
                        self.low[v] = self.low[v].min(self.low[w]);
                    }
                    Some(iw) if self.on_stack[w] => self.low[v] = self.low[v].min(iw),
                    _ => {}
                }
            }
            if Some(self.low[v]) == self.index[v] {
                let mut comp = Vec::new();
                while let Some(w) = self.stack.pop() {
                    self.on_stack[w] = false;
                    comp.push(w);
                    if w == v {
                        break;
                    }
                }
                if comp.len() > 1 {
                    comp.sort();
                    self.out.push(comp);
                }
            }
        }
    }
    let mut adj = vec![Vec::new(); nodes];
    for &(a, b) in edges {
        adj[a].push(b);
    }
    let mut out = Vec::new();
    let mut t = Tarjan {
        adj,
        index: vec![None; nodes],
        low: vec![0; nodes],
        on_stack: vec![false; nodes],
        stack: Vec::new(),
        next: 0,
        out: &mut out,
    };
    for v in 0..nodes {
        if t.index[v].is_none() {
            t.visit(v);
        }
    }
    out.sort();
    out
}

/// A cycle among the entries of one folder: the folder, its entries in
/// the cycle, and the edges between them with an example path each.
struct Cycle {
    folder: String,
    entries: Vec<String>,
    edges: Vec<String>,
}

/// Every cycle in every folder of `src/`.
fn all_cycles(sources: &[Source]) -> Vec<Cycle> {
    let edges = file_edges(sources);
    // Folder → its entries (files and subfolders), and each file's entry in
    // each folder above it.
    let mut folders: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let entry_in = |rel: &str, folder: &str| -> Option<String> {
        let rest = if folder.is_empty() {
            rel
        } else {
            rel.strip_prefix(folder)?.strip_prefix('/')?
        };
        Some(match rest.find('/') {
            Some(k) => format!("{}/", &rest[..k]),
            None => rest.to_string(),
        })
    };
    for s in sources {
        let parts: Vec<&str> = s.rel.split('/').collect();
        for d in 0..parts.len() {
            let folder = parts[..d].join("/");
            let e = entry_in(&s.rel, &folder).unwrap();
            folders.entry(folder).or_default().insert(e);
        }
    }
    let mut out = Vec::new();
    for (folder, entries) in &folders {
        let names: Vec<&String> = entries.iter().collect();
        let id = |e: &str| names.iter().position(|n| n.as_str() == e).unwrap();
        let mut level = BTreeSet::new();
        let mut why: BTreeMap<(usize, usize), String> = BTreeMap::new();
        for (&(a, b), path) in &edges {
            let (ra, rb) = (&sources[a].rel, &sources[b].rel);
            if let (Some(ea), Some(eb)) = (entry_in(ra, folder), entry_in(rb, folder)) {
                if ea != eb {
                    let key = (id(&ea), id(&eb));
                    level.insert(key);
                    why.entry(key)
                        .or_insert_with(|| format!("{ra} uses {path}"));
                }
            }
        }
        for comp in cycles(names.len(), &level) {
            let edges = why
                .iter()
                .filter(|((a, b), _)| comp.contains(a) && comp.contains(b))
                .map(|((a, b), w)| format!("{} → {} ({w})", names[*a], names[*b]))
                .collect();
            out.push(Cycle {
                folder: if folder.is_empty() {
                    "src".into()
                } else {
                    format!("src/{folder}")
                },
                entries: comp.iter().map(|&k| names[k].clone()).collect(),
                edges,
            });
        }
    }
    out
}

fn src_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn no_source_file_is_over_600_lines() {
    let sources = read_sources(&src_dir());
    let long: Vec<String> = sources
        .iter()
        .filter(|s| s.lines > MAX_LINES)
        .map(|s| format!("src/{} ({} lines)", s.rel, s.lines))
        .inspect(|l| println!("{l}"))
        .filter(|l| !KNOWN_LONG.iter().any(|k| l.starts_with(&format!("{k} "))))
        .collect();
    assert!(
        long.is_empty(),
        "files over {MAX_LINES} lines:\n  {}",
        long.join("\n  ")
    );
    let stale: Vec<_> = KNOWN_LONG
        .iter()
        .filter(|k| {
            !sources
                .iter()
                .any(|s| format!("src/{}", s.rel) == **k && s.lines > MAX_LINES)
        })
        .collect();
    assert!(
        stale.is_empty(),
        "known long files that are short now (remove them): {stale:?}"
    );
}

#[test]
fn no_import_loop_between_modules_or_files() {
    let found = all_cycles(&read_sources(&src_dir()));
    let mut bad = Vec::new();
    for c in &found {
        let known = KNOWN_CYCLES.contains(&c.folder.as_str());
        let text = format!(
            "{}: {}\n    {}",
            c.folder,
            c.entries.join(", "),
            c.edges.join("\n    ")
        );
        println!("{}{text}", if known { "known: " } else { "" });
        if !known {
            bad.push(text);
        }
    }
    assert!(bad.is_empty(), "import loops:\n  {}", bad.join("\n  "));
    let stale: Vec<_> = KNOWN_CYCLES
        .iter()
        .filter(|f| !found.iter().any(|c| c.folder == **f))
        .collect();
    assert!(
        stale.is_empty(),
        "known cycles that are gone (remove them): {stale:?}"
    );
}

#[test]
fn the_cycle_finder_finds_a_loop_of_three_and_no_loop_in_a_diamond() {
    // 0 → 1 → 2 → 0, and 3 hanging off 2.
    let ring: BTreeSet<_> = [(0, 1), (1, 2), (2, 0), (2, 3)].into();
    assert_eq!(cycles(4, &ring), vec![vec![0, 1, 2]]);
    // 0 → 1 → 3, 0 → 2 → 3: two ways down, no way back.
    let diamond: BTreeSet<_> = [(0, 1), (0, 2), (1, 3), (2, 3)].into();
    assert!(cycles(4, &diamond).is_empty());
    // Two separate loops.
    let two: BTreeSet<_> = [(0, 1), (1, 0), (2, 3), (3, 2), (1, 2)].into();
    assert_eq!(cycles(4, &two), vec![vec![0, 1], vec![2, 3]]);
}

#[test]
fn paths_resolve_through_re_exports_and_inline_modules() {
    let src = r#"
        // use crate::commented::Out;
        use super::{Name, other::Thing as T};
        pub use child::Item;
        fn f() { let s = "crate::in_string::X"; crate::math::norm(x); }
        #[cfg(test)]
        mod tests { use super::*; }
    "#;
    let module = vec!["a".to_string(), "b".to_string()];
    let f = facts(&lex(src), &module);
    let refs: Vec<String> = f
        .refs
        .iter()
        .map(|(here, segs)| format!("{}|{}", here.join("::"), segs.join("::")))
        .collect();
    assert_eq!(
        refs,
        [
            "a::b|super::Name",
            "a::b|super::other::Thing",
            "a::b|crate::math::norm",
            "a::b::tests|super::*",
        ]
    );
    assert_eq!(
        f.reexports,
        vec![(
            "Item".to_string(),
            vec!["child".to_string(), "Item".to_string()]
        )]
    );
    assert_eq!(
        absolute(&module, &["super".into(), "Name".into()]),
        Some(vec!["a".to_string(), "Name".to_string()])
    );
}
