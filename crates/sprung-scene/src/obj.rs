//! Reading surface meshes from Wavefront OBJ files (with the `tobj` crate): every object of
//! the file, triangulated, position indices only (seams of normals or texture coordinates do
//! not split the surface).
//!
//! The file is read here (so that a missing or unreadable file is reported with the path and
//! the operating system's reason) and parsed by `tobj` from memory; a parse error names the
//! path, what `tobj` found wrong and, where it can be found, the line.

use std::path::{Path, PathBuf};

use crate::reader::{Item, Res};

/// Vertices (m) and triangles of a mesh.
pub(crate) type Mesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// The file `item` names, relative to the scene file's folder `dir`.
fn resolve(item: &Item, dir: Option<&Path>) -> Res<PathBuf> {
    let p = Path::new(item.str()?);
    Ok(match dir {
        Some(d) if p.is_relative() => d.join(p),
        _ => p.to_path_buf(),
    })
}

/// Vertices (metres) and triangles of the OBJ file that `item` names.
pub(crate) fn read(item: &Item, dir: Option<&Path>) -> Res<Mesh> {
    let path = resolve(item, dir)?;
    let shown = path.display();
    let bytes =
        std::fs::read(&path).map_err(|e| item.err(format!("cannot read the mesh {shown}: {e}")))?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        item.err(format!(
            "the mesh {shown} is not an OBJ text file: line {line} is not UTF-8 text"
        ))
    })?;
    let (vertices, triangles) = parse(text).map_err(|(reason, line)| match line {
        Some(l) => item.err(format!("the mesh {shown}: line {l}: {reason}")),
        None => item.err(format!("the mesh {shown}: {reason}")),
    })?;
    if triangles.is_empty() {
        return Err(item.err(format!(
            "the mesh {shown} has no faces (an OBJ surface needs 'v x y z' and 'f a b c' lines)"
        )));
    }
    if vertices.len() > crate::values::MAX_PARTICLES {
        return Err(item.err(format!(
            "the mesh {shown} has more than {} vertices",
            crate::values::MAX_PARTICLES
        )));
    }
    Ok((vertices, triangles))
}

/// Vertices and triangles of OBJ text, or what is wrong with it and the line, if known.
fn parse(text: &str) -> Result<Mesh, (String, Option<usize>)> {
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ..tobj::LoadOptions::default()
    };
    // Materials are not used: every `mtllib` is skipped.
    let no_materials = |_: &Path| Err(tobj::LoadError::OpenFileFailed);
    let (models, _materials) = tobj::load_obj_buf(&mut text.as_bytes(), &opts, no_materials)
        .map_err(|e| (e.to_string(), bad_line(text, &e)))?;
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for m in &models {
        let base = vertices.len() as u32;
        let mesh = &m.mesh;
        vertices.extend(
            mesh.positions
                .chunks_exact(3)
                .map(|p| [f64::from(p[0]), f64::from(p[1]), f64::from(p[2])]),
        );
        triangles.extend(
            mesh.indices
                .chunks_exact(3)
                .map(|t| [base + t[0], base + t[1], base + t[2]]),
        );
    }
    Ok((vertices, triangles))
}

/// The 1-based line of `text` that gives `tobj` the error `e`, where it can be told.
fn bad_line(text: &str, e: &tobj::LoadError) -> Option<usize> {
    use tobj::LoadError as E;
    let numbers = |words: &[&str], n: usize| {
        words.len() >= n && words[..n].iter().all(|w| w.parse::<f32>().is_ok())
    };
    let total = text
        .lines()
        .filter(|l| l.split_whitespace().next() == Some("v"))
        .count() as i64;
    let mut seen = 0i64;
    for (k, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let key = words.next();
        let rest: Vec<&str> = words.collect();
        // The vertex index of a face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`.
        let vertex = |w: &&str| w.split('/').next().and_then(|v| v.parse::<i64>().ok());
        let bad = match (key, e) {
            (Some("v"), E::PositionParseError) => !numbers(&rest, 3),
            (Some("vt"), E::TexcoordParseError) => !numbers(&rest, 2),
            (Some("vn"), E::NormalParseError) => !numbers(&rest, 3),
            (Some("f" | "l"), E::FaceParseError) => rest.iter().any(|w| vertex(w).is_none()),
            (Some("f" | "l"), E::FaceVertexOutOfBounds) => rest
                .iter()
                .filter_map(vertex)
                .any(|i| if i > 0 { i > total } else { seen + i < 0 }),
            _ => false,
        };
        if bad {
            return Some(k + 1);
        }
        if key == Some("v") {
            seen += 1;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::parse;

    #[test]
    fn a_square_of_two_triangles() {
        let (v, t) = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
        assert_eq!(v.len(), 4);
        assert_eq!(t.len(), 2);
    }

    #[test]
    fn parse_errors_name_the_reason_and_the_line() {
        let e = parse("v 0 0 0\nv 1 0 zero\nv 0 1 0\nf 1 2 3\n").unwrap_err();
        assert_eq!(e, ("position parse error".to_string(), Some(2)));
        let e = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\n# a face\nf 1 2 x\n").unwrap_err();
        assert_eq!(e, ("face parse error".to_string(), Some(5)));
        let e = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n").unwrap_err();
        assert_eq!(e, ("face vertex index out of bounds".to_string(), Some(5)));
    }
}
