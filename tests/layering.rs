//! The layer order documented in `src/lib.rs` holds: no module imports (`crate::…` in
//! code, not in comments or its unit tests) from a higher layer, nor from another module
//! of its own layer. Submodules (`stl/parser/mod.rs`, `verify/bounds.rs`, …) belong to
//! their top module; a `tests.rs` file is a module's unit tests; `cli/` is the binary
//! and sits above every layer.

use std::collections::BTreeMap;
use std::path::Path;

/// Module → layer, from the table in `src/lib.rs`'s docs (`//! | 3 | problem | … |`).
fn layers() -> BTreeMap<String, usize> {
    let lib = std::fs::read_to_string("src/lib.rs").unwrap();
    let mut out = BTreeMap::new();
    for line in lib.lines() {
        let cells: Vec<&str> = line
            .trim_start_matches("//!")
            .split('|')
            .map(str::trim)
            .collect();
        if cells.len() < 4 {
            continue;
        }
        let Ok(layer) = cells[1].parse::<usize>() else {
            continue;
        };
        for m in cells[2].split(',') {
            out.insert(m.trim().to_string(), layer);
        }
    }
    out
}

/// The `crate::x` imports of a source file's code: comment lines and everything from
/// its `#[cfg(test)]` module on are left out.
fn imports(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let code = line.trim_start();
        if code.starts_with("#[cfg(test)]") {
            break;
        }
        if code.starts_with("//") {
            continue;
        }
        let code = code.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            rest = &rest[i + 7..];
            let word = |s: &str| -> String {
                s.trim_start()
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect()
            };
            match rest.strip_prefix('{') {
                // `crate::{a::b, c}` (on one line)
                Some(group) => {
                    let inner = group.split('}').next().unwrap_or("");
                    out.extend(inner.split(',').map(|part| (n + 1, word(part))));
                }
                None => out.push((n + 1, word(rest))),
            }
        }
    }
    out
}

fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The top module a file belongs to: `src/stl/parser/mod.rs` → `stl`.
fn module_of(path: &Path) -> String {
    let rel = path.strip_prefix("src").unwrap();
    let first = rel
        .components()
        .next()
        .unwrap()
        .as_os_str()
        .to_string_lossy();
    first.trim_end_matches(".rs").to_string()
}

fn violations(layers: &BTreeMap<String, usize>) -> Vec<String> {
    let mut files = Vec::new();
    sources(Path::new("src"), &mut files);
    files.sort();
    let mut out = Vec::new();
    for f in files {
        let module = module_of(&f);
        if module == "main" || module == "lib" || module == "cli" {
            continue;
        }
        // unit tests in a file of their own (`#[cfg(test)] mod tests;`), like an inline
        // `#[cfg(test)]` module
        if f.file_name().is_some_and(|n| n == "tests.rs") {
            continue;
        }
        let Some(&own) = layers.get(&module) else {
            out.push(format!(
                "{}: module `{module}` is in no layer of src/lib.rs",
                f.display()
            ));
            continue;
        };
        let text = std::fs::read_to_string(&f).unwrap();
        for (line, target) in imports(&text) {
            if target == module {
                continue;
            }
            match layers.get(&target) {
                Some(&l) if l < own => {}
                Some(&l) => out.push(format!(
                    "{}:{line}: `{module}` (layer {own}) imports `{target}` (layer {l})",
                    f.display()
                )),
                None => out.push(format!(
                    "{}:{line}: `{module}` imports `{target}`, which is in no layer",
                    f.display()
                )),
            }
        }
    }
    out
}

#[test]
fn no_module_imports_from_a_higher_layer() {
    let layers = layers();
    assert!(
        layers.len() >= 20,
        "the layer table in src/lib.rs: {layers:?}"
    );
    let bad = violations(&layers);
    assert!(
        bad.is_empty(),
        "imports against the layer order:\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_check_sees_an_upward_import() {
    // the order reversed for two modules that do depend on each other
    let mut layers = layers();
    layers.insert("stl".into(), 100);
    let bad = violations(&layers);
    assert!(
        bad.iter().any(|b| b.contains("imports `stl`")),
        "problem imports stl, so moving stl up must be seen: {bad:?}"
    );
}
