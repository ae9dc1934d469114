//! The repository's house rules, checked on its sources (docs/design.md, "House rules"):
//!
//! - no `.rs` file over [`MAX_LINES`] lines outside tests (a file's trailing `#[cfg(test)]`
//!   module, `tests/` and `benches/` folders do not count), except the files of
//!   [`BEING_SPLIT`];
//! - no comment cites the external reference file by section or an issue by number: what a
//!   comment needs is in the repository's own docs (docs/*.md), which it cites;
//! - no import cycle between the files of a crate: the graph of `use` and inline paths
//!   (`crate::…`, `super::…`, `self::…`, child modules) from each file to the file that
//!   defines the name, re-exports followed, has no cycle, except those of [`KNOWN_CYCLES`].
//!
//! Plain std and a line scanner, so that it builds in seconds.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// "A file over ~500 lines is asking to be split."
const MAX_LINES: usize = 500;

/// Files over [`MAX_LINES`] that are being split in parallel work; each entry says by whom.
/// Remove an entry once its file is under the limit (the test prints stale entries).
const BEING_SPLIT: &[&str] = &[];

/// Import cycles known and left for now, each by one file of the cycle, with why.
const KNOWN_CYCLES: &[&str] = &[];

/// The repository root (this crate is one folder below it).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("testing/ is inside the repository")
        .to_path_buf()
}

/// Every `.rs` file of the repository, relative to its root, outside build output and hidden
/// folders.
fn rust_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, root: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = fs::read_dir(dir) else {
            return;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') || name == "target" {
                continue;
            }
            if path.is_dir() {
                walk(&path, root, out);
            } else if name.ends_with(".rs") {
                out.push(
                    path.strip_prefix(root)
                        .expect("below the root")
                        .to_path_buf(),
                );
            }
        }
    }
    let root = root();
    let mut files = Vec::new();
    walk(&root, &root, &mut files);
    files.sort();
    files
}

/// Forward slashes, for messages and the allow-list.
fn display(path: &Path) -> String {
    path.to_string_lossy().replace('\\', "/")
}

fn is_test_or_bench(path: &Path) -> bool {
    path.components()
        .any(|c| matches!(c.as_os_str().to_str(), Some("tests" | "benches")))
}

/// Lines before the file's first column-0 `#[cfg(test)]` (its unit tests come last).
fn lines_outside_tests(text: &str) -> usize {
    text.lines()
        .take_while(|line| !line.starts_with("#[cfg(test)]"))
        .count()
}

#[test]
fn no_file_is_over_the_line_limit_outside_tests() {
    let root = root();
    let mut over = Vec::new();
    let mut stale = Vec::new();
    for file in rust_files() {
        if is_test_or_bench(&file) {
            continue;
        }
        let text = fs::read_to_string(root.join(&file)).expect("a readable source file");
        let lines = lines_outside_tests(&text);
        let name = display(&file);
        let allowed = BEING_SPLIT.contains(&name.as_str());
        if lines > MAX_LINES && !allowed {
            over.push(format!("{name}: {lines} lines"));
        } else if lines <= MAX_LINES && allowed {
            stale.push(name);
        }
    }
    if !stale.is_empty() {
        println!("BEING_SPLIT entries now under {MAX_LINES} lines (remove them): {stale:?}");
    }
    assert!(
        over.is_empty(),
        "files over {MAX_LINES} lines outside tests (split them along their ideas):\n{}",
        over.join("\n")
    );
}

/// The comment part of a line (after `//`), ignoring `//` inside a string literal on a
/// best-effort basis (an odd count of quotes before it).
fn comment_of(line: &str) -> Option<&str> {
    let mut search = 0;
    while let Some(found) = line[search..].find("//") {
        let at = search + found;
        let quotes = line[..at].matches('"').count() - line[..at].matches("\\\"").count();
        if quotes.is_multiple_of(2) {
            return Some(&line[at..]);
        }
        search = at + 2;
    }
    None
}

/// A citation a comment must not make: the external reference by section, or an issue by
/// number (the word, an optional plural and `#`, then digits; any case).
fn forbidden_citation(comment: &str) -> Option<&'static str> {
    let reference = concat!("REFERENCE", " §");
    if comment.contains(reference) {
        return Some("cites the external reference by section");
    }
    let lower = comment.to_lowercase();
    let mut rest = lower.as_str();
    while let Some(at) = rest.find("issue") {
        let before_ok = at == 0 || !rest.as_bytes()[at - 1].is_ascii_alphanumeric();
        let after = rest[at + "issue".len()..].trim_start_matches('s');
        let number = after.trim_start().trim_start_matches('#');
        let spaced = after.starts_with(' ') || after.starts_with('#');
        if before_ok && spaced && number.starts_with(|c: char| c.is_ascii_digit()) {
            return Some("cites an issue by number");
        }
        rest = &rest[at + "issue".len()..];
    }
    None
}

#[test]
fn the_citation_scanner_sees_what_it_should() {
    assert!(forbidden_citation(concat!("// see REFERENCE", " §3")).is_some());
    assert!(forbidden_citation("//! Issue 4's claims").is_some());
    assert!(forbidden_citation("// as issue #12 asked").is_some());
    assert!(forbidden_citation("// issues 3 and 4").is_some());
    assert!(forbidden_citation("// docs/reference.md §1").is_none());
    assert!(forbidden_citation("// the issue is the friction").is_none());
    assert!(forbidden_citation("// tissue 3").is_none());
    assert_eq!(comment_of(r#"let s = "a // b"; // c"#), Some("// c"));
}

#[test]
fn no_comment_cites_an_issue_or_the_external_reference() {
    let root = root();
    let mut found = Vec::new();
    for file in rust_files() {
        let text = fs::read_to_string(root.join(&file)).expect("a readable source file");
        for (i, line) in text.lines().enumerate() {
            if let Some(why) = comment_of(line).and_then(forbidden_citation) {
                found.push(format!(
                    "{}:{}: {why}: {}",
                    display(&file),
                    i + 1,
                    line.trim()
                ));
            }
        }
    }
    assert!(
        found.is_empty(),
        "comments citing what is not in the repository (move what they need into docs/*.md and cite that):\n{}",
        found.join("\n")
    );
}

/// One crate's module tree: module path (`["two_rate", "run"]`) → file, from its root file.
struct ModuleTree {
    files: BTreeMap<Vec<String>, PathBuf>,
}

/// The code of a file, comments removed and everything from its first column-0
/// `#[cfg(test)]` on left out (unit tests import their parent: not a cycle).
fn code_of(text: &str) -> String {
    let mut out = String::new();
    let mut in_block = false;
    for line in text.lines() {
        if line.starts_with("#[cfg(test)]") {
            break;
        }
        let mut line = line.to_string();
        if in_block {
            match line.find("*/") {
                Some(end) => {
                    line = line[end + 2..].to_string();
                    in_block = false;
                }
                None => continue,
            }
        }
        if let Some(comment) = comment_of(&line) {
            let cut = line.len() - comment.len();
            line.truncate(cut);
        }
        if let Some(start) = line.find("/*") {
            in_block = !line[start..].contains("*/");
            line.truncate(start);
        }
        out.push_str(&line);
        out.push('\n');
    }
    out
}

/// `mod name;` declarations of a file: (name, `#[path]` if any).
fn declared_modules(code: &str) -> Vec<(String, Option<String>)> {
    let mut out = Vec::new();
    let mut path_attr = None;
    for line in code.lines() {
        let line = line.trim();
        if let Some(rest) = line.strip_prefix("#[path = \"") {
            path_attr = rest.split('"').next().map(String::from);
            continue;
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        let Some(at) = words.iter().position(|w| *w == "mod") else {
            if !line.starts_with("#[") {
                path_attr = None;
            }
            continue;
        };
        let visibility_only = words[..at]
            .iter()
            .all(|w| w.starts_with("pub") || w.starts_with("#["));
        if let (true, Some(name)) = (visibility_only, words.get(at + 1)) {
            if let Some(name) = name.strip_suffix(';') {
                out.push((name.to_string(), path_attr.take()));
            }
        }
        path_attr = None;
    }
    out
}

impl ModuleTree {
    fn new(root: &Path, crate_root: &Path) -> Self {
        let mut files = BTreeMap::new();
        let mut stack = vec![(Vec::new(), crate_root.to_path_buf())];
        while let Some((module, file)) = stack.pop() {
            let Ok(text) = fs::read_to_string(root.join(&file)) else {
                continue;
            };
            // Children of `a.rs` live in `a/`, of `mod.rs`, `lib.rs`, `main.rs` next to it.
            let name = file.file_stem().unwrap().to_string_lossy().into_owned();
            let dir = if module.is_empty() || name == "mod" {
                file.parent().unwrap().to_path_buf()
            } else {
                file.with_extension("")
            };
            for (child, path) in declared_modules(&code_of(&text)) {
                let child_file = match path {
                    Some(p) => file.parent().unwrap().join(p),
                    None if root.join(dir.join(format!("{child}.rs"))).exists() => {
                        dir.join(format!("{child}.rs"))
                    }
                    None => dir.join(&child).join("mod.rs"),
                };
                let mut path = module.clone();
                path.push(child);
                stack.push((path, child_file));
            }
            files.insert(module, file);
        }
        Self { files }
    }

    /// The file whose module is the longest prefix of `path`, and the rest of the path.
    fn locate<'a>(&self, path: &'a [String]) -> (&Vec<String>, &'a [String]) {
        for len in (0..=path.len()).rev() {
            if let Some((module, _)) = self.files.get_key_value(&path[..len]) {
                return (module, &path[len..]);
            }
        }
        unreachable!("the crate root is a prefix of every path")
    }
}

/// The `use` trees of a code text, flattened: (path segments, name bound).
fn use_paths(code: &str) -> Vec<(Vec<String>, String)> {
    fn expand(prefix: &[String], tree: &str, out: &mut Vec<(Vec<String>, String)>) {
        let tree = tree.trim();
        if tree.is_empty() {
            return;
        }
        if let Some(open) = tree.find('{') {
            let mut base = prefix.to_vec();
            base.extend(
                tree[..open]
                    .split("::")
                    .map(str::trim)
                    .filter(|s| !s.is_empty())
                    .map(String::from),
            );
            let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
            let (mut depth, mut start) = (0, 0);
            for (i, c) in inner.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        expand(&base, &inner[start..i], out);
                        start = i + 1;
                    }
                    _ => {}
                }
            }
            expand(&base, &inner[start..], out);
            return;
        }
        let (path, alias) = match tree.split_once(" as ") {
            Some((p, a)) => (p, Some(a.trim())),
            None => (tree, None),
        };
        let mut segments = prefix.to_vec();
        segments.extend(path.split("::").map(str::trim).map(String::from));
        if segments.last().is_some_and(|s| s == "self") {
            segments.pop();
        }
        let name = alias
            .map(String::from)
            .or_else(|| segments.last().cloned())
            .unwrap_or_default();
        out.push((segments, name));
    }
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(at) = rest.find("use ") {
        let starts_item = rest[..at]
            .chars()
            .next_back()
            .is_none_or(|c| c.is_whitespace() || c == ';' || c == '{' || c == '}');
        let Some(end) = rest[at..].find(';') else {
            break;
        };
        if starts_item {
            expand(&[], &rest[at + 4..at + end], &mut out);
        }
        rest = &rest[at + end..];
    }
    out
}

/// Paths written inline in code: `crate::a::b`, `super::a`, `self::a` (segments).
fn inline_paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for head in ["crate::", "super::", "self::"] {
        let mut rest = code;
        while let Some(at) = rest.find(head) {
            let before_ok = rest[..at]
                .chars()
                .next_back()
                .is_none_or(|c| !(c.is_alphanumeric() || c == '_' || c == ':'));
            let tail = &rest[at..];
            let end = tail
                .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                .unwrap_or(tail.len());
            // `crate::{…}` is a use tree, which `use_paths` reads.
            let tree = tail[end..].starts_with('{');
            if before_ok && !tree {
                let segments: Vec<String> = tail[..end]
                    .split("::")
                    .filter(|s| !s.is_empty())
                    .map(String::from)
                    .collect();
                out.push(segments);
            }
            rest = &rest[at + head.len()..];
        }
    }
    out
}

/// A crate's file graph: file → files it names things from (→ the first path that does).
fn file_graph(root: &Path, crate_root: &Path) -> BTreeMap<PathBuf, BTreeMap<PathBuf, String>> {
    let tree = ModuleTree::new(root, crate_root);
    // What each module's `use` items bind: name → absolute path.
    let mut binds: BTreeMap<Vec<String>, BTreeMap<String, Vec<String>>> = BTreeMap::new();
    let mut paths: BTreeMap<Vec<String>, Vec<Vec<String>>> = BTreeMap::new();
    for (module, file) in &tree.files {
        let code = code_of(&fs::read_to_string(root.join(file)).unwrap_or_default());
        let absolute = |segments: &[String]| -> Option<Vec<String>> {
            let mut base = module.clone();
            let mut rest = segments;
            match rest.first().map(String::as_str) {
                Some("crate") => {
                    base.clear();
                    rest = &rest[1..];
                }
                Some("self") => rest = &rest[1..],
                Some("super") => {
                    while rest.first().is_some_and(|s| s == "super") {
                        base.pop()?;
                        rest = &rest[1..];
                    }
                }
                // A child module of this one (edition 2018 paths); anything else is a crate.
                Some(first)
                    if tree
                        .files
                        .contains_key(&[module.clone(), vec![first.to_string()]].concat()) => {}
                _ => return None,
            }
            base.extend(rest.iter().cloned());
            Some(base)
        };
        let mut module_paths = Vec::new();
        let entry = binds.entry(module.clone()).or_default();
        for (segments, name) in use_paths(&code) {
            if let Some(path) = absolute(&segments) {
                entry.insert(name, path.clone());
                module_paths.push(path);
            }
        }
        module_paths.extend(inline_paths(&code).iter().filter_map(|p| absolute(p)));
        paths.insert(module.clone(), module_paths);
    }
    // The file that defines `path`, following `use` re-exports (bounded against loops).
    let defining_file = |path: &[String]| -> PathBuf {
        let mut path = path.to_vec();
        for _ in 0..16 {
            let (module, rest) = tree.locate(&path);
            let next = rest
                .first()
                .and_then(|name| binds.get(module).and_then(|b| b.get(name)))
                .map(|target| [target.clone(), rest[1..].to_vec()].concat());
            match next {
                Some(next) if next != path => path = next,
                _ => return tree.files[module].clone(),
            }
        }
        tree.files[tree.locate(&path).0].clone()
    };
    let mut graph: BTreeMap<PathBuf, BTreeMap<PathBuf, String>> = BTreeMap::new();
    for (module, file) in &tree.files {
        let targets = graph.entry(file.clone()).or_default();
        for path in &paths[module] {
            let target = defining_file(path);
            if &target != file {
                targets
                    .entry(target)
                    .or_insert_with(|| format!("crate::{}", path.join("::")));
            }
        }
    }
    graph
}

/// The import cycles of `graph`: its strongly connected components of more than one file
/// (Tarjan's algorithm), each sorted.
fn cycles<V>(graph: &BTreeMap<PathBuf, BTreeMap<PathBuf, V>>) -> Vec<Vec<PathBuf>> {
    struct Search<'g, V> {
        graph: &'g BTreeMap<PathBuf, BTreeMap<PathBuf, V>>,
        index: BTreeMap<&'g PathBuf, usize>,
        low: BTreeMap<&'g PathBuf, usize>,
        stack: Vec<&'g PathBuf>,
        found: Vec<Vec<PathBuf>>,
    }
    impl<'g, V> Search<'g, V> {
        fn visit(&mut self, node: &'g PathBuf) {
            let n = self.index.len();
            self.index.insert(node, n);
            self.low.insert(node, n);
            self.stack.push(node);
            for next in self.graph.get(node).into_iter().flat_map(BTreeMap::keys) {
                let Some((next, _)) = self.graph.get_key_value(next) else {
                    continue;
                };
                if !self.index.contains_key(next) {
                    self.visit(next);
                    let low = self.low[node].min(self.low[next]);
                    self.low.insert(node, low);
                } else if self.stack.contains(&next) {
                    let low = self.low[node].min(self.index[next]);
                    self.low.insert(node, low);
                }
            }
            if self.low[node] == self.index[node] {
                let mut component = Vec::new();
                while let Some(top) = self.stack.pop() {
                    component.push(top.clone());
                    if top == node {
                        break;
                    }
                }
                if component.len() > 1 {
                    component.sort();
                    self.found.push(component);
                }
            }
        }
    }
    let mut search = Search {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        found: Vec::new(),
    };
    for node in graph.keys() {
        if !search.index.contains_key(node) {
            search.visit(node);
        }
    }
    search.found
}

/// The crate roots of the repository: `src/lib.rs` and `src/main.rs` of every package.
fn crate_roots() -> Vec<PathBuf> {
    let root = root();
    rust_files()
        .into_iter()
        .filter(|f| {
            let name = display(f);
            (name.ends_with("src/lib.rs") || name.ends_with("src/main.rs"))
                && root
                    .join(f.parent().unwrap().parent().unwrap())
                    .join("Cargo.toml")
                    .exists()
        })
        .collect()
}

#[test]
fn the_cycle_finder_finds_a_parent_child_cycle_and_not_a_chain() {
    let p = |s: &str| PathBuf::from(s);
    let edges = |to: &[&str]| -> BTreeMap<PathBuf, ()> { to.iter().map(|t| (p(t), ())).collect() };
    let chain = BTreeMap::from([
        (p("lib.rs"), edges(&["a.rs"])),
        (p("a.rs"), edges(&["b.rs"])),
        (p("b.rs"), edges(&[])),
    ]);
    assert!(cycles(&chain).is_empty());
    let cycle = BTreeMap::from([
        (p("lib.rs"), edges(&["a/mod.rs"])),
        (p("a/mod.rs"), edges(&["a/b.rs"])),
        (p("a/b.rs"), edges(&["a/mod.rs"])),
    ]);
    assert_eq!(cycles(&cycle), [vec![p("a/b.rs"), p("a/mod.rs")]]);
    let uses = use_paths("use crate::{a::X, b::{self, Y as Z}};\nuse super::c;");
    let names: Vec<_> = uses
        .iter()
        .map(|(p, n)| (p.join("::"), n.as_str()))
        .collect();
    assert_eq!(
        names,
        [
            ("crate::a::X".to_string(), "X"),
            ("crate::b".to_string(), "b"),
            ("crate::b::Y".to_string(), "Z"),
            ("super::c".to_string(), "c"),
        ]
    );
}

#[test]
fn no_crate_has_an_import_cycle_between_its_files() {
    let root = root();
    let mut found = Vec::new();
    for crate_root in crate_roots() {
        let graph = file_graph(&root, &crate_root);
        for component in cycles(&graph) {
            if component
                .iter()
                .any(|f| KNOWN_CYCLES.contains(&display(f).as_str()))
            {
                continue;
            }
            // Name the edges inside the component, so that the report says what to move.
            let edges: Vec<String> = component
                .iter()
                .flat_map(|from| {
                    graph[from]
                        .iter()
                        .filter(|(to, _)| component.contains(to))
                        .map(move |(to, why)| {
                            format!("{} → {} ({why})", display(from), display(to))
                        })
                })
                .collect();
            found.push(format!(
                "{}:\n  {}",
                display(&crate_root),
                edges.join("\n  ")
            ));
        }
    }
    assert!(
        found.is_empty(),
        "import cycles between files (move what both sides need into a third file):\n{}",
        found.join("\n")
    );
}
