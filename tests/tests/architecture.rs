//! The architecture invariants of ARCHITECTURE.md, checked on the source: no module imports
//! another in a cycle, skyglow-core's folders import only the layers below them in the order that
//! ARCHITECTURE.md declares, the model crate does no I/O, and the core has no GPU and no window.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the workspace")
        .to_path_buf()
}

/// Every `.rs` file under `src`, by module path (`fast::field::kernel`; `""` for the crate root).
fn modules(src: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("a source folder") {
            let path = entry.expect("an entry").path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let relative = path
                    .strip_prefix(src)
                    .expect("under src")
                    .with_extension("");
                let mut parts: Vec<String> = relative
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                if matches!(
                    parts.last().map(String::as_str),
                    Some("mod" | "lib" | "main")
                ) {
                    parts.pop();
                }
                let text = std::fs::read_to_string(&path).expect("a source file");
                out.insert(parts.join("::"), code_of(&text));
            }
        }
    }
    out
}

/// The code of a file, less its comments and its unit tests (which may use anything).
fn code_of(text: &str) -> String {
    let body = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    body.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The paths a module names that start with `crate::` or `super::`, resolved to module paths
/// of the crate (`crate::{a, b::c}` groups included), as written: `a::b::Item`.
fn named_paths(module: &str, code: &str) -> Vec<String> {
    let mut out = Vec::new();
    // `super` is the module one up (a file's folder module; a folder module's own parent).
    let mut parent: Vec<&str> = module.split("::").filter(|p| !p.is_empty()).collect();
    parent.pop();
    for (prefix, base) in [("crate::", Vec::new()), ("super::", parent)] {
        let mut rest = code;
        while let Some(i) = rest.find(prefix) {
            let before = rest[..i].chars().last();
            rest = &rest[i + prefix.len()..];
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                continue;
            }
            let path: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            let path = path.trim_end_matches(':').to_string();
            let mut heads = vec![path.clone()];
            if rest[path.len()..].starts_with("::{") || rest[path.len()..].starts_with('{') {
                let group = &rest[path.len()..];
                let open = group.find('{').unwrap_or(0);
                let close = group.find('}').unwrap_or(group.len());
                for item in group[open + 1..close].split(',') {
                    let item = item.trim().split(" as ").next().unwrap_or("").trim();
                    if !item.is_empty() && item != "self" {
                        heads.push(
                            format!("{path}::{item}")
                                .trim_start_matches(':')
                                .to_string(),
                        );
                    }
                }
            }
            for head in heads.into_iter().filter(|h| !h.is_empty()) {
                let mut full: Vec<String> = base.iter().map(|s| s.to_string()).collect();
                full.extend(head.split("::").filter(|s| !s.is_empty()).map(String::from));
                out.push(full.join("::"));
            }
        }
    }
    out
}

/// The module graph of a crate: each module and the other modules it uses.
fn graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let modules = modules(src);
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (module, code) in &modules {
        let mut uses = BTreeSet::new();
        for path in named_paths(module, code) {
            let parts: Vec<&str> = path.split("::").collect();
            // The longest prefix that is a module of the crate.
            let target = (1..=parts.len())
                .rev()
                .map(|k| parts[..k].join("::"))
                .find(|m| modules.contains_key(m));
            if let Some(target) = target
                && target != *module
                && !module.starts_with(&format!("{target}::"))
            {
                uses.insert(target);
            }
        }
        edges.insert(module.clone(), uses);
    }
    edges
}

/// A cycle of modules, if there is one.
fn cycle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        m: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(m.to_string(), 1);
        path.push(m.to_string());
        for n in edges.get(m).into_iter().flatten() {
            match state.get(n.as_str()).copied().unwrap_or(0) {
                1 => {
                    let start = path.iter().position(|p| p == n).unwrap_or(0);
                    let mut cycle = path[start..].to_vec();
                    cycle.push(n.clone());
                    return Some(cycle);
                }
                0 => {
                    if let Some(c) = visit(n, edges, state, path) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        path.pop();
        state.insert(m.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in edges.keys() {
        if state.get(m).copied().unwrap_or(0) == 0
            && let Some(c) = visit(m, edges, &mut state, &mut Vec::new())
        {
            return Some(c);
        }
    }
    None
}

/// The core's layers as ARCHITECTURE.md declares them, lowest first: the list between its
/// `<!-- layers -->` and `<!-- /layers -->` lines, one folder (or file) a line, `- name: ...`.
fn declared_layers() -> Vec<String> {
    let text =
        std::fs::read_to_string(workspace().join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let start = text
        .find("<!-- layers -->")
        .expect("a <!-- layers --> list");
    let end = text
        .find("<!-- /layers -->")
        .expect("a <!-- /layers --> line");
    text[start..end]
        .lines()
        .filter_map(|l| l.trim().strip_prefix("- `"))
        .filter_map(|l| l.split('`').next())
        .map(|l| l.trim_end_matches(".rs").trim_end_matches('/').to_string())
        .collect()
}

const CRATES: [&str; 6] = [
    "crates/skyglow-model/src",
    "crates/skyglow-core/src",
    "crates/skyglow-gpu/src",
    "crates/skyglow-cli/src",
    "crates/skyglow-output/src",
    "crates/viewer/src",
];

#[test]
fn no_module_of_any_crate_imports_another_in_a_cycle() {
    for src in CRATES {
        let edges = graph(&workspace().join(src));
        assert!(!edges.is_empty(), "{src}: no modules read");
        if let Some(c) = cycle(&edges) {
            panic!(
                "{src}: the modules {} import each other in a cycle",
                c.join(" -> ")
            );
        }
    }
}

/// The graph reader sees a cycle that is there: two modules that name each other.
#[test]
fn the_cycle_check_finds_a_cycle() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    std::fs::write(dir.path().join("lib.rs"), "mod a;\nmod b;\n").expect("write");
    std::fs::write(dir.path().join("a.rs"), "use crate::b::B;\npub struct A;\n").expect("write");
    std::fs::write(dir.path().join("b.rs"), "pub struct B(crate::a::A);\n").expect("write");
    assert!(cycle(&graph(dir.path())).is_some());
    std::fs::write(dir.path().join("b.rs"), "pub struct B;\n").expect("write");
    assert!(cycle(&graph(dir.path())).is_none());
}

#[test]
fn each_layer_of_the_core_imports_only_the_layers_below_it() {
    let layers = declared_layers();
    assert!(
        layers.len() >= 8,
        "ARCHITECTURE.md lists the layers: {layers:?}"
    );
    let src = workspace().join("crates/skyglow-core/src");
    let edges = graph(&src);
    let layer_of = |module: &str| {
        let top = module.split("::").next().unwrap_or("");
        layers.iter().position(|l| l == top)
    };
    for (module, uses) in &edges {
        if module.is_empty() {
            continue; // lib.rs declares the layers and re-exports from them.
        }
        let mine = layer_of(module)
            .unwrap_or_else(|| panic!("{module} is in no layer that ARCHITECTURE.md lists"));
        for used in uses {
            let theirs = layer_of(used).unwrap_or(0);
            assert!(
                theirs <= mine,
                "{module} (layer {}) imports {used} (layer {}), above it",
                layers[mine],
                layers[theirs]
            );
        }
    }
}

#[test]
fn the_model_crate_does_no_io_and_depends_on_serde_alone() {
    let src = workspace().join("crates/skyglow-model/src");
    for (module, code) in modules(&src) {
        for io in [
            "std::fs",
            "std::env",
            "std::net",
            "std::process",
            "std::io",
            "File::",
        ] {
            assert!(!code.contains(io), "skyglow-model's {module} uses {io}");
        }
    }
    let manifest = std::fs::read_to_string(workspace().join("crates/skyglow-model/Cargo.toml"))
        .expect("the model's manifest");
    let dependencies = manifest
        .split("[dependencies]")
        .nth(1)
        .and_then(|d| d.split("\n[").next())
        .unwrap_or("");
    let names: Vec<&str> = dependencies
        .lines()
        .filter_map(|l| l.split(['.', '=']).next())
        .map(str::trim)
        .filter(|n| !n.is_empty())
        .collect();
    assert_eq!(names, ["serde"], "the model's dependencies");
}

#[test]
fn the_core_has_no_gpu_no_window_and_reads_the_environment_only_for_the_users_cache() {
    let manifest = std::fs::read_to_string(workspace().join("crates/skyglow-core/Cargo.toml"))
        .expect("the core's manifest");
    for crate_name in ["wgpu", "naga", "egui", "eframe", "winit"] {
        assert!(
            !manifest.contains(crate_name),
            "skyglow-core depends on {crate_name}"
        );
    }
    for (module, code) in modules(&workspace().join("crates/skyglow-core/src")) {
        if module != "fast::cache" {
            assert!(
                !code.contains("std::env::var"),
                "skyglow-core's {module} reads the environment"
            );
        }
    }
}
