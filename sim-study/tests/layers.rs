//! The crate is layers: no file imports, directly or through others, a file that imports it.
//! Reads the `mod`, `use` and `crate::`/`super::` paths of `src/` (the test modules inside a
//! file are left out: they import their own file) and looks for a circle.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Module path of every `.rs` file under `dir` (`lib.rs` and `mod.rs` are their folder's).
fn modules(root: &Path, dir: &Path, out: &mut BTreeMap<Vec<String>, PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src dir") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            modules(root, &path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            let rel = path
                .strip_prefix(root)
                .expect("under src")
                .with_extension("");
            let mut parts: Vec<String> = rel
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            if matches!(parts.last().map(String::as_str), Some("lib" | "mod")) {
                parts.pop();
            }
            out.insert(parts, path);
        }
    }
}

/// The code of a file without comments and without its `#[cfg(test)] mod ... { }` tail.
fn code(text: &str) -> String {
    let text = text.split("#[cfg(test)]\nmod ").next().unwrap_or(text);
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The paths a file names: `crate::a::b` and `super::a` anywhere, and the paths inside
/// `use crate::{a, b::{c, d}}` groups, each as written after its root.
fn named_paths(code: &str) -> Vec<(String, Vec<String>)> {
    let mut out = Vec::new();
    // Whitespace only where it separates two words (`use crate`, `b as c`).
    let mut tokens = String::new();
    let mut gap = false;
    for c in code.chars() {
        if c.is_whitespace() {
            gap = true;
            continue;
        }
        let word = |c: char| c.is_alphanumeric() || c == '_';
        if gap && word(c) && tokens.ends_with(word) {
            tokens.push(' ');
        }
        gap = false;
        tokens.push(c);
    }
    for root in ["crate", "super"] {
        let mut rest = tokens.as_str();
        while let Some(i) = rest.find(&format!("{root}::")) {
            let boundary =
                i == 0 || !rest[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_');
            let after = &rest[i + root.len() + 2..];
            if boundary {
                let mut stack = vec![Vec::<String>::new()];
                let mut word = String::new();
                let mut depth = 0usize;
                // After `b as`, the alias until the next `,` or `}`.
                let mut alias = false;
                for c in after.chars() {
                    match c {
                        ' ' => {
                            if !word.is_empty() {
                                stack
                                    .last_mut()
                                    .expect("stack")
                                    .push(std::mem::take(&mut word));
                            }
                            alias = true;
                        }
                        c if alias && (c.is_alphanumeric() || c == '_') => {}
                        c if c.is_alphanumeric() || c == '_' => word.push(c),
                        ':' => {
                            if !word.is_empty() {
                                stack
                                    .last_mut()
                                    .expect("stack")
                                    .push(std::mem::take(&mut word));
                            }
                        }
                        '{' => {
                            depth += 1;
                            let top = stack.last().cloned().unwrap_or_default();
                            stack.push(top);
                        }
                        ',' if depth > 0 => {
                            alias = false;
                            let mut p = stack.pop().expect("stack");
                            if !word.is_empty() {
                                p.push(std::mem::take(&mut word));
                            }
                            out.push((root.to_string(), p));
                            let parent = stack.last().cloned().unwrap_or_default();
                            stack.push(parent);
                        }
                        '}' if depth > 0 => {
                            alias = false;
                            depth -= 1;
                            let mut p = stack.pop().expect("stack");
                            if !word.is_empty() {
                                p.push(std::mem::take(&mut word));
                            }
                            out.push((root.to_string(), p));
                        }
                        _ => break,
                    }
                }
                let mut p = stack.pop().unwrap_or_default();
                if !word.is_empty() {
                    p.push(word);
                }
                out.push((root.to_string(), p));
            }
            rest = after;
        }
    }
    out
}

/// The file module that `path` (from module `from`'s root) lands in: its longest prefix that
/// is a file.
fn resolve<'m>(
    files: &'m BTreeMap<Vec<String>, PathBuf>,
    path: &[String],
) -> Option<&'m Vec<String>> {
    (0..=path.len())
        .rev()
        .find_map(|n| files.get_key_value(&path[..n]).map(|(k, _)| k))
}

#[test]
fn no_file_imports_a_file_that_imports_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = BTreeMap::new();
    modules(&root, &root, &mut files);
    let mut edges: BTreeMap<Vec<String>, Vec<Vec<String>>> = BTreeMap::new();
    for (module, path) in &files {
        let code = code(&std::fs::read_to_string(path).expect("source"));
        let mut targets = Vec::new();
        for line in code.lines() {
            let line = line.trim();
            let decl = line.strip_prefix("pub ").unwrap_or(line);
            if let Some(name) = decl.strip_prefix("mod ").and_then(|r| r.strip_suffix(';')) {
                let mut child = module.clone();
                child.push(name.trim().to_string());
                targets.push(child);
            }
        }
        for (root_kind, p) in named_paths(&code) {
            let mut full = if root_kind == "crate" {
                Vec::new()
            } else {
                module[..module.len().saturating_sub(1)].to_vec()
            };
            full.extend(p.into_iter().filter(|s| s != "self"));
            if let Some(t) = resolve(&files, &full) {
                targets.push(t.clone());
            }
        }
        targets.retain(|t| t != module && files.contains_key(t));
        targets.sort();
        targets.dedup();
        edges.insert(module.clone(), targets);
    }
    // A circle is an edge a -> b with a path b -> ... -> a.
    let reaches = |from: &Vec<String>, to: &Vec<String>| {
        let mut seen = vec![from.clone()];
        let mut todo = vec![from.clone()];
        while let Some(m) = todo.pop() {
            for n in edges.get(&m).into_iter().flatten() {
                if n == to {
                    return true;
                }
                if !seen.contains(n) {
                    seen.push(n.clone());
                    todo.push(n.clone());
                }
            }
        }
        false
    };
    let name = |m: &Vec<String>| {
        if m.is_empty() {
            "lib".into()
        } else {
            m.join("/")
        }
    };
    let circles: Vec<String> = edges
        .iter()
        .flat_map(|(a, bs)| bs.iter().map(move |b| (a, b)))
        .filter(|(a, b)| reaches(b, a))
        .map(|(a, b)| format!("{} -> {}", name(a), name(b)))
        .collect();
    assert!(
        edges.len() > 20,
        "read only {} files: is src/ where it was?",
        edges.len()
    );
    assert!(
        circles.is_empty(),
        "import circles between files:\n{}",
        circles.join("\n")
    );
}

/// The path reader sees grouped, nested and inline paths (else the test above could pass on a
/// crate full of circles).
#[test]
fn path_reader_sees_grouped_nested_and_inline_paths() {
    let code = code(
        "use crate::a::{b, c::{d, e as f}};\nuse super::f::G as H;\nfn x() { crate::h::i(); }\n\
         // use crate::commented;\n#[cfg(test)]\nmod tests { use crate::in_tests; }",
    );
    let strings = |p: &[String]| p.join("::");
    let found: Vec<String> = named_paths(&code)
        .iter()
        .map(|(r, p)| format!("{r}::{}", strings(p)))
        .collect();
    for want in [
        "crate::a::b",
        "crate::a::c::d",
        "crate::a::c::e",
        "super::f::G",
        "crate::h::i",
    ] {
        assert!(found.iter().any(|f| f == want), "{want} not in {found:?}");
    }
    assert!(
        !found
            .iter()
            .any(|f| f.contains("commented") || f.contains("in_tests"))
    );
}
