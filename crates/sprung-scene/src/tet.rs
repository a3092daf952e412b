//! Tetrahedral meshes for `[[soft_bodies]]` of type `mesh`: TetGen's `.node` and `.ele` files
//! (the plain-text pair that TetGen, Gmsh, fTetWild and most tetrahedralisers write), or
//! `vertices` with `tetrahedra` (or `triangles`) written in the scene itself.
//!
//! A `.node` file: a header `<points> 3 <attributes> <boundary marker 0|1>`, then one line
//! per point `<index> <x> <y> <z> [attributes] [marker]`. An `.ele` file: a header
//! `<tetrahedra> <4|10> <attributes>`, then `<index> <n1> <n2> <n3> <n4> [...]`. Indices start
//! at 0 or 1 (the first point's index says which), `#` starts a comment.

use std::path::{Path, PathBuf};

use crate::reader::{Item, Res};

/// Vertices (m) and tetrahedra of a mesh.
pub(crate) type TetMesh = (Vec<[f64; 3]>, Vec<[u32; 4]>);

/// Whether `path` names a TetGen file (`.node` or `.ele`).
pub(crate) fn is_tetgen(path: &str) -> bool {
    let ext = Path::new(path).extension().and_then(|e| e.to_str());
    matches!(
        ext.map(str::to_ascii_lowercase).as_deref(),
        Some("node" | "ele")
    )
}

/// The data lines of a TetGen file: (line number, fields), comments and blank lines left out.
fn data_lines(text: &str) -> impl Iterator<Item = (usize, Vec<&str>)> {
    text.lines().enumerate().filter_map(|(k, l)| {
        let l = l.split('#').next().unwrap_or("");
        let f: Vec<&str> = l.split_whitespace().collect();
        (!f.is_empty()).then_some((k + 1, f))
    })
}

/// The `.node` and `.ele` files that `item` names (either one; the other has the same stem).
pub(crate) fn read(item: &Item, dir: Option<&Path>) -> Res<TetMesh> {
    let p = Path::new(item.str()?);
    let p: PathBuf = match dir {
        Some(d) if p.is_relative() => d.join(p),
        _ => p.to_path_buf(),
    };
    let (node, ele) = (p.with_extension("node"), p.with_extension("ele"));
    let load = |f: &Path| {
        std::fs::read_to_string(f)
            .map_err(|e| item.err(format!("cannot read the mesh file {}: {e}", f.display())))
    };
    let (nt, et) = (load(&node)?, load(&ele)?);
    let (vertices, base) =
        parse_node(&nt).map_err(|m| item.err(format!("{}: {m}", node.display())))?;
    let tets = parse_ele(&et, vertices.len(), base)
        .map_err(|m| item.err(format!("{}: {m}", ele.display())))?;
    if vertices.len() > crate::values::MAX_PARTICLES {
        return Err(item.err(format!(
            "the mesh {} has more than {} vertices",
            node.display(),
            crate::values::MAX_PARTICLES
        )));
    }
    Ok((vertices, tets))
}

fn number(s: &str, line: usize, what: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(format!(
            "line {line}: {what} must be a finite number, found '{s}'"
        )),
    }
}

fn whole(s: &str, line: usize, what: &str) -> Result<usize, String> {
    s.parse::<usize>()
        .map_err(|_| format!("line {line}: {what} must be a whole number >= 0, found '{s}'"))
}

/// Points of a `.node` file and the index of its first point (0 or 1).
fn parse_node(text: &str) -> Result<(Vec<[f64; 3]>, usize), String> {
    let mut lines = data_lines(text);
    let (l, h) = lines
        .next()
        .ok_or("the file is empty (expected a header: <points> 3 <attributes> <markers>)")?;
    let n = whole(h[0], l, "the number of points")?;
    let dim = h.get(1).map_or(Ok(3), |d| whole(d, l, "the dimension"))?;
    if dim != 3 {
        return Err(format!(
            "line {l}: the points must be 3-dimensional, found dimension {dim}"
        ));
    }
    let mut pts = Vec::with_capacity(n.min(1 << 20));
    let mut base = 0;
    for (l, f) in lines.by_ref().take(n) {
        if f.len() < 4 {
            return Err(format!(
                "line {l}: expected <index> <x> <y> <z>, found {} field(s)",
                f.len()
            ));
        }
        let id = whole(f[0], l, "the point index")?;
        if pts.is_empty() {
            if id > 1 {
                return Err(format!(
                    "line {l}: the first point must be numbered 0 or 1, found {id}"
                ));
            }
            base = id;
        }
        if id != base + pts.len() {
            return Err(format!(
                "line {l}: points must be numbered in order; expected {}, found {id}",
                base + pts.len()
            ));
        }
        pts.push([
            number(f[1], l, "x")?,
            number(f[2], l, "y")?,
            number(f[3], l, "z")?,
        ]);
    }
    if pts.len() < n {
        return Err(format!(
            "the header announces {n} points, found {}",
            pts.len()
        ));
    }
    if pts.len() < 4 {
        return Err(format!(
            "a tetrahedral mesh needs at least 4 points, found {}",
            pts.len()
        ));
    }
    Ok((pts, base))
}

/// Tetrahedra of an `.ele` file over `points` points numbered from `base`.
fn parse_ele(text: &str, points: usize, base: usize) -> Result<Vec<[u32; 4]>, String> {
    let mut lines = data_lines(text);
    let (l, h) = lines
        .next()
        .ok_or("the file is empty (expected a header: <tetrahedra> <4|10> <attributes>)")?;
    let n = whole(h[0], l, "the number of tetrahedra")?;
    let per = h
        .get(1)
        .map_or(Ok(4), |d| whole(d, l, "the nodes per tetrahedron"))?;
    if per != 4 && per != 10 {
        return Err(format!(
            "line {l}: tetrahedra must have 4 or 10 nodes, found {per}"
        ));
    }
    let mut tets = Vec::with_capacity(n.min(1 << 20));
    for (l, f) in lines.by_ref().take(n) {
        if f.len() < 1 + per {
            return Err(format!(
                "line {l}: expected <index> and {per} node indices, found {} field(s)",
                f.len()
            ));
        }
        let mut t = [0u32; 4];
        for (k, s) in f[1..5].iter().enumerate() {
            let id = whole(s, l, "a node index")?;
            if id < base || id - base >= points {
                return Err(format!(
                    "line {l}: tetrahedron {} names node {id}, but the mesh has nodes {base} to {}",
                    f[0],
                    base + points - 1
                ));
            }
            t[k] = (id - base) as u32;
        }
        if (0..4).any(|a| (a + 1..4).any(|b| t[a] == t[b])) {
            return Err(format!(
                "line {l}: tetrahedron {} repeats a node ({:?})",
                f[0],
                t.map(|i| i as usize + base)
            ));
        }
        tets.push(t);
    }
    if tets.len() < n {
        return Err(format!(
            "the header announces {n} tetrahedra, found {}",
            tets.len()
        ));
    }
    if tets.is_empty() {
        return Err("the mesh has no tetrahedra".into());
    }
    Ok(tets)
}

/// `N` vertex indices per element of the array `item` (e.g. `tetrahedra = [[0, 1, 2, 3]]`),
/// each below `vertices`.
pub(crate) fn inline_elements<const N: usize>(
    item: &Item,
    vertices: usize,
    what: &str,
) -> Res<Vec<[u32; N]>> {
    let mut out = Vec::new();
    for e in item.array()? {
        let ids = e.array()?;
        if ids.len() != N {
            return Err(e.err(format!(
                "a {what} has {N} vertex indices, found {}",
                ids.len()
            )));
        }
        let mut t = [0u32; N];
        for (o, i) in t.iter_mut().zip(&ids) {
            let k = i.count(0)?;
            if k >= vertices {
                return Err(i.err(format!(
                    "vertex {k} does not exist: there are {vertices} vertices (0 to {})",
                    vertices.saturating_sub(1)
                )));
            }
            *o = k as u32;
        }
        if (0..N).any(|a| (a + 1..N).any(|b| t[a] == t[b])) {
            return Err(e.err(format!("a {what} repeats a vertex: {t:?}")));
        }
        out.push(t);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_one_based_pair_with_comments_attributes_and_markers() {
        let node = "# a tetrahedron\n4 3 1 1\n1 0 0 0 7.5 1\n2 1 0 0 7.5 1\n\n3 0 1 0 7.5 1 # top\n4 0 0 1 7.5 1\n";
        let ele = "1 4 0\n1 1 2 3 4\n";
        let (pts, base) = parse_node(node).unwrap();
        assert_eq!(base, 1);
        assert_eq!(
            pts,
            vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        );
        assert_eq!(parse_ele(ele, 4, 1).unwrap(), vec![[0, 1, 2, 3]]);
        // Ten-node (quadratic) tetrahedra: the corners are the first four.
        let ele10 = "1 10 0\n1 1 2 3 4 1 1 1 1 1 1\n";
        assert_eq!(parse_ele(ele10, 4, 1).unwrap(), vec![[0, 1, 2, 3]]);
    }

    #[test]
    fn bad_files_name_the_line_and_what_is_allowed() {
        let node = "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n";
        assert_eq!(
            parse_ele("1 4 0\n0 0 1 2 4\n", 4, 0).unwrap_err(),
            "line 2: tetrahedron 0 names node 4, but the mesh has nodes 0 to 3"
        );
        assert_eq!(
            parse_ele("1 4 0\n0 0 1 1 3\n", 4, 0).unwrap_err(),
            "line 2: tetrahedron 0 repeats a node ([0, 1, 1, 3])"
        );
        assert_eq!(
            parse_ele("2 4 0\n0 0 1 2 3\n", 4, 0).unwrap_err(),
            "the header announces 2 tetrahedra, found 1"
        );
        assert_eq!(
            parse_ele("1 6 0\n", 4, 0).unwrap_err(),
            "line 1: tetrahedra must have 4 or 10 nodes, found 6"
        );
        assert_eq!(
            parse_node("4 2 0 0\n").unwrap_err(),
            "line 1: the points must be 3-dimensional, found dimension 2"
        );
        assert_eq!(
            parse_node(&node.replace("2 0 1 0", "5 0 1 0")).unwrap_err(),
            "line 4: points must be numbered in order; expected 2, found 5"
        );
        assert_eq!(
            parse_node(&node.replace("1 1 0 0", "1 nan 0 0")).unwrap_err(),
            "line 3: x must be a finite number, found 'nan'"
        );
        assert!(parse_node("").unwrap_err().starts_with("the file is empty"));
    }
}
