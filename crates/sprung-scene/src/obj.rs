//! Reading surface meshes from Wavefront OBJ files (with the `tobj` crate): every object of
//! the file, triangulated, position indices only (seams of normals or texture coordinates do
//! not split the surface).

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
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ..tobj::LoadOptions::default()
    };
    let (models, _materials) = tobj::load_obj(&path, &opts)
        .map_err(|e| item.err(format!("cannot read the mesh {}: {e}", path.display())))?;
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
    if triangles.is_empty() {
        return Err(item.err(format!("the mesh {} has no faces", path.display())));
    }
    if vertices.len() > crate::parse::MAX_PARTICLES {
        return Err(item.err(format!(
            "the mesh {} has more than {} vertices",
            path.display(),
            crate::parse::MAX_PARTICLES
        )));
    }
    Ok((vertices, triangles))
}
