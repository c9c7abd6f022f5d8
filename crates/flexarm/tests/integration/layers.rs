//! The layer check: in every crate of the workspace, the top-level modules must not import each
//! other in a cycle (issue 10). A module `a` and its submodules `a/…` are one node; the crate
//! root (`lib.rs`, `main.rs`) is not a node. An edge `a → b` is any `crate::b` path in `a`'s
//! non-test code (`use crate::b…`, `use crate::{b, …}`, an inline `crate::b::f()`), or a
//! `super::b` in a top-level file. Test code — a file named `tests.rs`, and everything from a
//! `#[cfg(test)]` line to the end of a file (our convention: the test module comes last) — is
//! left out: tests may use any layer.
//!
//! On failure the message names the cycle, e.g. `sim → feedback → sim`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The top-level module a source file belongs to (`None` for the crate root).
fn node_of(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?;
    let first = rel.components().next()?.as_os_str().to_str()?.to_string();
    let name = first.strip_suffix(".rs").unwrap_or(&first).to_string();
    if rel.components().count() == 1 && (name == "lib" || name == "main") {
        return None;
    }
    Some(name)
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The identifiers directly after `prefix` (`crate::`) in `code`: `crate::a::b` gives `a`,
/// `crate::{a::x, b}` gives `a` and `b`.
fn targets(code: &str, prefix: &str) -> Vec<String> {
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let mut from = 0;
    while let Some(i) = code[from..].find(prefix) {
        let at = from + i;
        from = at + prefix.len();
        // Not the tail of a longer path or identifier (`$crate::`, `my_crate::`).
        if at > 0 {
            let c = bytes[at - 1] as char;
            if c.is_alphanumeric() || c == '_' || c == '$' {
                continue;
            }
        }
        let rest = &code[from..];
        if let Some(group) = rest.strip_prefix('{') {
            // Top-level items of the group, up to its closing brace.
            let mut depth = 0usize;
            let mut item = String::new();
            for c in group.chars() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        out.push(ident(item.trim()));
                        item.clear();
                        continue;
                    }
                    _ => {}
                }
                if depth == 0 {
                    item.push(c);
                }
            }
            out.push(ident(item.trim()));
        } else {
            out.push(ident(rest));
        }
    }
    out.retain(|s| !s.is_empty() && s != "self");
    out
}

/// Non-test code of a file: without comments' text (doc examples may name any module) and
/// without anything from `#[cfg(test)]` on.
fn code_of(text: &str) -> String {
    let mut code = String::new();
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with("#[cfg(test)]") {
            break;
        }
        if t.starts_with("//") {
            continue;
        }
        code.push_str(line);
        code.push('\n');
    }
    code
}

/// The module graph of the crate whose sources are in `src`.
fn graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut nodes = BTreeSet::new();
    for f in &files {
        if let Some(n) = node_of(src, f) {
            nodes.insert(n);
        }
    }
    let mut g: BTreeMap<String, BTreeSet<String>> =
        nodes.iter().map(|n| (n.clone(), BTreeSet::new())).collect();
    for f in &files {
        let Some(from) = node_of(src, f) else {
            continue;
        };
        if f.file_name().is_some_and(|n| n == "tests.rs") {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        let code = code_of(&text);
        let mut to = targets(&code, "crate::");
        // `super::b` in a top-level file names the sibling `b`.
        if f.parent() == Some(src) {
            to.extend(targets(&code, "super::"));
        }
        for t in to {
            if t != from && nodes.contains(&t) {
                g.get_mut(&from).unwrap().insert(t);
            }
        }
    }
    g
}

/// A cycle in `g`, as its nodes with the first repeated at the end, if there is one.
fn find_cycle(g: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    // 0 unvisited, 1 on the stack, 2 done.
    fn visit(
        n: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for m in &g[n] {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                1 => {
                    let start = stack.iter().position(|s| s == m).unwrap();
                    let mut c = stack[start..].to_vec();
                    c.push(m.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(m, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in g.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
            let mut stack = Vec::new();
            if let Some(c) = visit(n, g, &mut state, &mut stack) {
                return Some(c);
            }
        }
    }
    None
}

fn crates_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn the_parser_finds_every_form_of_reference() {
    let code = "use crate::a::X;\nuse crate::{b::{Y, Z}, c, self};\nfn f() { crate::d::g(); $crate::e; my_crate::f; }\n";
    assert_eq!(targets(code, "crate::"), ["a", "b", "c", "d"]);
    let g: BTreeMap<String, BTreeSet<String>> = [
        ("a", vec!["b"]),
        ("b", vec!["c"]),
        ("c", vec!["a"]),
        ("d", vec![]),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.into_iter().map(String::from).collect()))
    .collect();
    assert_eq!(find_cycle(&g).unwrap(), ["a", "b", "c", "a"]);
    let code = code_of("use crate::a;\n// crate::b\n#[cfg(test)]\nuse crate::c;\n");
    assert!(code.contains("crate::a") && !code.contains("crate::b") && !code.contains("crate::c"));
}

/// Every crate of the workspace (each directory under `crates/` with a `src/`).
#[test]
fn no_crate_has_a_module_cycle() {
    let mut checked = Vec::new();
    let mut failures = Vec::new();
    let mut dirs: Vec<_> = std::fs::read_dir(crates_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("src").is_dir())
        .collect();
    dirs.sort();
    for dir in dirs {
        let name = dir.file_name().unwrap().to_string_lossy().to_string();
        let g = graph(&dir.join("src"));
        if let Some(c) = find_cycle(&g) {
            failures.push(format!("{name}: {}", c.join(" → ")));
        }
        checked.push(name);
    }
    assert!(
        checked.iter().any(|c| c == "flexarm") && checked.len() >= 4,
        "{checked:?}"
    );
    assert!(
        failures.is_empty(),
        "module cycles:\n{}",
        failures.join("\n")
    );
}

/// The modules of `ARCHITECTURE.md`'s table "Inside `flexarm`", in row order (bottom layer
/// first): the second column's name in backticks, a trailing `/` dropped.
fn architecture_rows() -> Vec<String> {
    let text = std::fs::read_to_string(crates_dir().join("../ARCHITECTURE.md")).unwrap();
    let start = text
        .find("### Inside `flexarm`")
        .expect("ARCHITECTURE.md has the section \"Inside `flexarm`\"");
    let mut rows = Vec::new();
    for line in text[start..].lines().skip(1) {
        if line.starts_with("### ") || line.starts_with("## ") {
            break;
        }
        let cells: Vec<&str> = line.split('|').collect();
        if cells.len() < 4 {
            continue;
        }
        let cell = cells[2].trim();
        if let Some(name) = cell.strip_prefix('`').and_then(|c| c.split('`').next()) {
            rows.push(name.trim_end_matches('/').to_string());
        }
    }
    rows
}

/// Issue 22: `ARCHITECTURE.md`'s rows are the layer order of `crates/flexarm`: every top-level
/// module has a row, and a module uses only modules in rows above it.
#[test]
fn architecture_rows_are_the_layer_order() {
    let rows = architecture_rows();
    let rank = |m: &str| rows.iter().position(|r| r == m);
    let g = graph(&crates_dir().join("flexarm/src"));
    let mut problems = Vec::new();
    for (from, tos) in &g {
        let Some(rf) = rank(from) else {
            problems.push(format!("`{from}` has no row in ARCHITECTURE.md"));
            continue;
        };
        for to in tos {
            if let Some(rt) = rank(to) {
                if rt >= rf {
                    problems.push(format!(
                        "`{from}` uses `{to}`, which is not in a row above it"
                    ));
                }
            }
        }
    }
    for r in &rows {
        if !g.contains_key(r) {
            problems.push(format!(
                "ARCHITECTURE.md names `{r}`, which is no module of crates/flexarm/src"
            ));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert!(rows.len() >= 25, "{rows:?}");
}
