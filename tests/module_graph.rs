//! The house rule of docs/architecture.md, held by a test: inside every crate the modules
//! depend on each other without a circle, and the experiments' compute modules do not
//! reach up into rendering, commands or the report.
//!
//! The graph is read from the source: a module depends on another when its code (not its
//! comments, not its `#[cfg(test)]` tail) names it through a `crate::` or `super::` path,
//! resolved to the longest module prefix that exists. A parent's `mod child;` line is
//! containment, not a dependency, so it is not counted.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Module = Vec<String>;
type Graph = BTreeMap<Module, BTreeSet<Module>>;

/// Every `.rs` file under `src` as (module path, code without comments and tests).
fn modules(src: &Path) -> BTreeMap<Module, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.insert(module_path(src, &path), code_of(&path));
            }
        }
    }
    out
}

fn module_path(src: &Path, file: &Path) -> Module {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Module = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    if parts.last().is_some_and(|p| p == "mod") {
        parts.pop();
    }
    if parts == ["lib"] || parts == ["main"] {
        parts.clear();
    }
    parts
}

fn code_of(file: &Path) -> String {
    let text = std::fs::read_to_string(file).unwrap();
    let text = text.split("#[cfg(test)]").next().unwrap_or_default();
    text.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Paths `crate::a::b` and `super::x` named in `code`, as segment lists.
fn named_paths(code: &str) -> Vec<(bool, Vec<String>)> {
    let mut out = Vec::new();
    for root in ["crate::", "super::"] {
        for (at, _) in code.match_indices(root) {
            let before = code[..at].chars().next_back();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            let rest = &code[at + root.len()..];
            let mut expand = |path: &str| {
                let segs = path.split("::").map(str::to_owned).collect();
                out.push((root == "super::", segs));
            };
            if let Some(group) = rest.strip_prefix('{') {
                // `use crate::{a, b::c}`: every item of the group (one level deep).
                let end = group.find('}').unwrap_or(group.len());
                for item in group[..end].split(',') {
                    expand(item.trim().trim_start_matches('{'));
                }
            } else {
                let end = rest
                    .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                    .unwrap_or(rest.len());
                expand(rest[..end].trim_end_matches(':'));
            }
        }
    }
    out
}

fn graph(src: &Path) -> Graph {
    let mods = modules(src);
    let mut g = Graph::new();
    for (m, code) in &mods {
        let deps = g.entry(m.clone()).or_default();
        for (is_super, segs) in named_paths(code) {
            let mut full: Module = if is_super {
                m[..m.len().saturating_sub(1)].to_vec()
            } else {
                Vec::new()
            };
            let mut segs = segs.as_slice();
            while segs.first().is_some_and(|s| s == "super") {
                full.pop();
                segs = &segs[1..];
            }
            full.extend(segs.iter().cloned());
            let target = (1..=full.len())
                .rev()
                .map(|k| full[..k].to_vec())
                .find(|k| mods.contains_key(k));
            // The crate root (re-exports, the crate's error type) is not a module of its own.
            if let Some(t) = target.filter(|t| t != m && !t.is_empty()) {
                deps.insert(t);
            }
        }
    }
    g
}

/// The strongly connected components of more than one module (Tarjan).
fn circles(g: &Graph) -> Vec<Vec<Module>> {
    struct Tarjan<'a> {
        g: &'a Graph,
        index: BTreeMap<&'a Module, usize>,
        low: BTreeMap<&'a Module, usize>,
        stack: Vec<&'a Module>,
        out: Vec<Vec<Module>>,
    }
    impl<'a> Tarjan<'a> {
        fn visit(&mut self, v: &'a Module) {
            let n = self.index.len();
            self.index.insert(v, n);
            self.low.insert(v, n);
            self.stack.push(v);
            for w in self.g.get(v).into_iter().flatten() {
                if !self.index.contains_key(w) {
                    self.visit(w);
                    let lw = self.low[w];
                    let lv = self.low.get_mut(v).unwrap();
                    *lv = (*lv).min(lw);
                } else if self.stack.contains(&w) {
                    let iw = self.index[w];
                    let lv = self.low.get_mut(v).unwrap();
                    *lv = (*lv).min(iw);
                }
            }
            if self.low[v] == self.index[v] {
                let mut comp = Vec::new();
                while let Some(w) = self.stack.pop() {
                    comp.push(w.clone());
                    if w == v {
                        break;
                    }
                }
                if comp.len() > 1 {
                    self.out.push(comp);
                }
            }
        }
    }
    let mut t = Tarjan {
        g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        out: Vec::new(),
    };
    for v in g.keys() {
        if !t.index.contains_key(v) {
            t.visit(v);
        }
    }
    t.out
}

fn crate_sources() -> Vec<PathBuf> {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates");
    let mut out: Vec<PathBuf> = std::fs::read_dir(crates)
        .unwrap()
        .map(|e| e.unwrap().path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    out.sort();
    out
}

#[test]
fn no_crate_has_a_module_circle() {
    let sources = crate_sources();
    assert!(sources.len() >= 9, "crates found: {sources:?}");
    for src in sources {
        let found = circles(&graph(&src));
        assert!(
            found.is_empty(),
            "{}: module circles {found:?}",
            src.display()
        );
    }
}

#[test]
fn the_experiments_layers_point_down() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/qpdw-experiments/src");
    let g = graph(&src);
    // The layers are folders: infra < compute < render < {commands, report}; a module
    // names only its own layer, the layers below and the crate root (ExperimentError).
    let rank = |top: &str| match top {
        "infra" => Some(0),
        "compute" => Some(1),
        "render" => Some(2),
        "commands" | "report" => Some(3),
        _ => None,
    };
    let mut checked = 0;
    for (m, deps) in &g {
        let Some(here) = m.first().and_then(|t| rank(t)) else {
            continue;
        };
        for d in deps {
            let Some(there) = d.first().and_then(|t| rank(t)) else {
                continue;
            };
            let same_top = d.first() == m.first();
            assert!(
                same_top || there < here || (here == 3 && there == 3),
                "{} (layer {here}) depends on {} (layer {there})",
                m.join("::"),
                d.join("::")
            );
            checked += 1;
        }
    }
    assert!(
        checked > 50 && g.contains_key(&vec!["compute".to_owned(), "evaluation".to_owned()]),
        "the graph reads the crate's layers ({checked} edges checked)"
    );
    // Inside `render::animate`, the recording (compute) names no renderer and no file
    // writer: nothing of `render` but itself, nothing above.
    let recording: Module = ["render", "animate", "recording"]
        .map(String::from)
        .to_vec();
    for d in &g[&recording] {
        let there = d.first().and_then(|t| rank(t));
        assert!(
            there.is_some_and(|r| r < 2) || d.is_empty(),
            "render::animate::recording depends on {}",
            d.join("::")
        );
    }
}

/// The detector itself: a planted circle is found, a chain is not.
#[test]
fn the_circle_detector_finds_a_planted_circle() {
    let m = |s: &str| vec![s.to_owned()];
    let mut g = Graph::new();
    g.insert(m("a"), [m("b")].into());
    g.insert(m("b"), [m("c")].into());
    g.insert(m("c"), BTreeSet::new());
    assert!(circles(&g).is_empty());
    g.get_mut(&m("c")).unwrap().insert(m("a"));
    let found = circles(&g);
    assert_eq!(found.len(), 1);
    assert_eq!(found[0].len(), 3);
    let paths = named_paths("use crate::{evaluation::gait, stats};\nlet x = super::run::SeedRun;");
    assert!(paths.contains(&(false, vec!["evaluation".into(), "gait".into()])));
    assert!(paths.contains(&(false, vec!["stats".into()])));
    assert!(paths.contains(&(true, vec!["run".into(), "SeedRun".into()])));
}
