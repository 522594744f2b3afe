//! The layers of ARCHITECTURE.md hold in the code: every `crate::` and
//! `super::` path in `src/` (comments and test modules left out) points
//! down the layers or within its own module, and the folders' import graph
//! has no loop. A new arrow up, or a loop between two folders, fails here
//! with the file and the path that made it. A folder's `mod.rs` naming its
//! own files by relative paths (`build::build`) is how the folder is made,
//! not an arrow, so only `crate::` and `super::` paths are read.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The top-level modules from the bottom layer up: a module may use only
/// those of lower layers (and its own). The last three are the binary's.
const LAYERS: &[&[&str]] = &[
    &["dem"],
    &["io"],
    &["measure", "tamping", "stones"],
    &["stages", "view"],
    &["scene"],
    &["run"],
    &["check", "study", "sweep", "bench"],
    &["render", "allocator"],
    &["app", "cli"],
    &["main"],
];

fn layer(module: &str) -> usize {
    LAYERS
        .iter()
        .position(|l| l.contains(&module))
        .unwrap_or_else(|| panic!("module '{module}' is in no layer of LAYERS"))
}

/// A source file: its module path (`["dem", "world", "build"]`; a `mod.rs`
/// is its folder's module) and its folder under `src/`.
struct Source {
    module: Vec<String>,
    folder: String,
    text: String,
}

fn sources(dir: &Path, out: &mut Vec<Source>) {
    for entry in std::fs::read_dir(dir).expect("src/ readable") {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(source(&path));
        }
    }
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn source(path: &Path) -> Source {
    let rel = path.strip_prefix(src()).expect("a file under src/");
    let folder = rel
        .parent()
        .map(|p| p.display().to_string())
        .unwrap_or_default();
    let mut module: Vec<String> = rel
        .with_extension("")
        .iter()
        .map(|s| s.to_string_lossy().into_owned())
        .collect();
    if module.last().is_some_and(|m| m == "mod" || m == "lib") {
        module.pop();
    }
    let text = std::fs::read_to_string(path).expect("a readable source file");
    Source {
        module,
        folder,
        text: code_only(&text),
    }
}

/// The text without comments and without the unit-test module at its end.
fn code_only(text: &str) -> String {
    let body = text.split("#[cfg(test)]\nmod tests").next().unwrap_or("");
    body.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every `crate::a::b…` and `super::…` path in `code`, resolved against
/// `module` to the longest known module it names.
fn targets(module: &[String], code: &str, known: &BTreeSet<Vec<String>>) -> Vec<Vec<String>> {
    let mut found = Vec::new();
    let bytes = code.as_bytes();
    for start in ["crate::", "super::"] {
        let mut from = 0;
        while let Some(at) = code[from..].find(start) {
            let at = from + at;
            from = at + start.len();
            if at > 0 && (bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_') {
                continue;
            }
            let path: String = code[at..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            let mut segments = path.split("::").filter(|s| !s.is_empty()).peekable();
            let mut base: Vec<String> = if segments.peek() == Some(&"crate") {
                segments.next();
                Vec::new()
            } else {
                module.to_vec()
            };
            while segments.peek() == Some(&"super") {
                segments.next();
                base.pop();
            }
            let mut resolved = base.clone();
            for s in segments {
                base.push(s.to_string());
                if known.contains(&base) {
                    resolved = base.clone();
                } else {
                    break;
                }
            }
            found.push(resolved);
        }
    }
    found
}

/// The arrows between modules, each with the file and path that draws it.
fn arrows() -> Vec<(Source, Vec<String>)> {
    let mut files = Vec::new();
    sources(&src(), &mut files);
    // the unit-test files of folders (`world/tests.rs`) test, not build, them
    files.retain(|f| f.module.last().is_none_or(|m| m != "tests"));
    let known: BTreeSet<Vec<String>> = files.iter().map(|f| f.module.clone()).collect();
    let mut out = Vec::new();
    for f in files {
        let to = targets(&f.module, &f.text, &known);
        for t in to {
            out.push((
                Source {
                    module: f.module.clone(),
                    folder: f.folder.clone(),
                    text: String::new(),
                },
                t,
            ));
        }
    }
    out
}

fn top(module: &[String]) -> &str {
    module.first().map_or("main", |m| m.as_str())
}

#[test]
fn every_arrow_between_top_level_modules_points_down_the_layers() {
    let mut up = Vec::new();
    for (from, to) in arrows() {
        let (a, b) = (top(&from.module), top(&to));
        if a != b && layer(b) >= layer(a) {
            up.push(format!("{} uses {}", from.module.join("::"), to.join("::")));
        }
    }
    assert!(
        up.is_empty(),
        "arrows up or across the layers:\n{}",
        up.join("\n")
    );
}

#[test]
fn the_folders_import_graph_has_no_loop() {
    let mut folders: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut why: BTreeMap<(String, String), String> = BTreeMap::new();
    let mut files = Vec::new();
    sources(&src(), &mut files);
    let folder_of: BTreeMap<Vec<String>, String> =
        files.into_iter().map(|f| (f.module, f.folder)).collect();
    for (from, to) in arrows() {
        let target = folder_of[&to].clone();
        if target != from.folder {
            why.entry((from.folder.clone(), target.clone()))
                .or_insert_with(|| format!("{} uses {}", from.module.join("::"), to.join("::")));
            folders.entry(from.folder).or_default().insert(target);
        }
    }
    // depth-first search for a back edge
    fn visit(
        f: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, bool>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        match state.get(f) {
            Some(true) => return None,
            Some(false) => {
                let i = path.iter().position(|p| p == f).expect("on the path");
                return Some(path[i..].iter().cloned().chain([f.to_string()]).collect());
            }
            None => {}
        }
        state.insert(f.to_string(), false);
        path.push(f.to_string());
        for next in graph.get(f).into_iter().flatten() {
            if let Some(cycle) = visit(next, graph, state, path) {
                return Some(cycle);
            }
        }
        path.pop();
        state.insert(f.to_string(), true);
        None
    }
    let mut state = BTreeMap::new();
    for f in folders.keys() {
        if let Some(cycle) = visit(f, &folders, &mut state, &mut Vec::new()) {
            let steps: Vec<String> = cycle
                .windows(2)
                .map(|w| why[&(w[0].clone(), w[1].clone())].clone())
                .collect();
            panic!("a loop between folders {cycle:?}:\n{}", steps.join("\n"));
        }
    }
}

#[test]
fn the_path_reader_resolves_crate_and_super_paths() {
    let known: BTreeSet<Vec<String>> = [vec!["dem"], vec!["dem", "world"], vec!["dem", "body"]]
        .into_iter()
        .map(|m| m.into_iter().map(String::from).collect())
        .collect();
    let here: Vec<String> = vec!["dem".into(), "world".into()];
    let code =
        code_only("use super::body::Bodies; // crate::io\nfn f() { crate::dem::World::new() }");
    let got = targets(&here, &code, &known);
    let names: Vec<String> = got.iter().map(|m| m.join("::")).collect();
    assert_eq!(names, ["dem", "dem::body"]);
}
