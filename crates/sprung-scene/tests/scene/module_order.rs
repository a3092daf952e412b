//! The crate's modules import one way (ARCHITECTURE.md: spans → reader → values → the
//! format's types → the section readers → parse → build): no module reaches, directly or
//! through others, back to one that imports it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Module name → the modules of this crate it names (`crate::x`), test code left out.
fn imports() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = BTreeMap::new();
    for entry in std::fs::read_dir(&src).unwrap() {
        let path = entry.unwrap().path();
        let Some(name) = path.file_stem().and_then(|s| s.to_str()) else {
            continue;
        };
        if path.extension().is_none_or(|e| e != "rs") || name == "lib" {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap();
        let mut deps = BTreeSet::new();
        for (i, _) in code.match_indices("crate::") {
            let rest = &code[i + "crate::".len()..];
            let end = rest
                .find(|c: char| !(c.is_ascii_lowercase() || c == '_' || c.is_ascii_digit()))
                .unwrap_or(rest.len());
            let dep = &rest[..end];
            if !dep.is_empty() && dep != name {
                deps.insert(dep.to_string());
            }
        }
        out.insert(name.to_string(), deps);
    }
    out
}

/// A cycle through `m`, if any (depth-first search).
fn cycle(
    m: &str,
    g: &BTreeMap<String, BTreeSet<String>>,
    path: &mut Vec<String>,
    done: &mut BTreeSet<String>,
) -> Option<Vec<String>> {
    if let Some(k) = path.iter().position(|p| p == m) {
        let mut c = path[k..].to_vec();
        c.push(m.to_string());
        return Some(c);
    }
    if done.contains(m) {
        return None;
    }
    path.push(m.to_string());
    for d in g.get(m).into_iter().flatten() {
        if g.contains_key(d)
            && let Some(c) = cycle(d, g, path, done)
        {
            return Some(c);
        }
    }
    path.pop();
    done.insert(m.to_string());
    None
}

#[test]
fn the_modules_import_one_way() {
    let g = imports();
    assert!(g.len() > 15, "found only {:?}", g.keys());
    // The order's fixed points: the leaves import nothing above them.
    assert!(g["spans"].is_empty(), "{:?}", g["spans"]);
    assert_eq!(g["reader"], BTreeSet::from(["spans".to_string()]));
    assert_eq!(g["values"], BTreeSet::from(["reader".to_string()]));
    let mut done = BTreeSet::new();
    for m in g.keys() {
        if let Some(c) = cycle(m, &g, &mut Vec::new(), &mut done) {
            panic!("modules import each other in a circle: {}", c.join(" → "));
        }
    }
}
