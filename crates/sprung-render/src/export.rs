//! Files for other tools: Wavefront OBJ surfaces, PLY surfaces and PC2 point caches
//! (Blender's Mesh Cache modifier), from plain arrays of positions, triangles and edges.
//!
//! Vertices are written in particle order, so vertex `i` (0-based; OBJ counts from 1) is
//! particle `i` in every file of one export and a point cache fits the OBJ it goes with.
//! Every file is written whole or not at all (a temporary file, then a rename).

use std::io::Write;
use std::path::Path;

use crate::RenderError;
use crate::io::write_atomic_with;

/// The 12 bytes a PC2 file starts with.
pub const PC2_MAGIC: &[u8; 12] = b"POINTCACHE2\0";
/// The PC2 version written.
pub const PC2_VERSION: i32 = 1;
/// Bytes of a PC2 header: magic, version, vertex count, start frame, sampling, frame count.
pub const PC2_HEADER_BYTES: usize = 32;

/// The edges drawn as lines in an exported surface: every edge that is not a side of one of
/// `triangles` (ropes, hair, a cloth's shear diagonals and bending springs), each pair of
/// particles once (the first occurrence kept, in edge order), self-loops dropped.
pub fn loose_edges(edges: &[[u32; 2]], triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    let mut seen: std::collections::HashSet<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| [key(t[0], t[1]), key(t[1], t[2]), key(t[2], t[0])])
        .collect();
    edges
        .iter()
        .filter(|e| e[0] != e[1] && seen.insert(key(e[0], e[1])))
        .copied()
        .collect()
}

/// Checks that every index of `triangles` and `lines` names one of `n` vertices and that
/// every position is finite.
fn check(
    positions: &[[f32; 3]],
    triangles: &[[u32; 3]],
    lines: &[[u32; 2]],
) -> Result<(), RenderError> {
    let n = positions.len();
    if let Some(i) = positions
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(RenderError::InvalidInput(format!(
            "vertex {i} has a non-finite position {:?}; only finite positions can be exported",
            positions[i]
        )));
    }
    let bad = |idx: &[u32]| idx.iter().find(|&&v| v as usize >= n).copied();
    for (k, t) in triangles.iter().enumerate() {
        if let Some(v) = bad(t) {
            return Err(RenderError::InvalidTopology(format!(
                "triangle {k} refers to vertex {v}, but there are only {n} vertices"
            )));
        }
    }
    for (k, l) in lines.iter().enumerate() {
        if let Some(v) = bad(l) {
            return Err(RenderError::InvalidTopology(format!(
                "line {k} refers to vertex {v}, but there are only {n} vertices"
            )));
        }
    }
    Ok(())
}

/// Writes a Wavefront OBJ: `v x y z` per vertex (the shortest text that reads back to the
/// same f32), then `f a b c` per triangle and `l a b` per line (1-based indices).
pub fn write_obj_to(
    w: &mut dyn Write,
    comment: &str,
    positions: &[[f32; 3]],
    triangles: &[[u32; 3]],
    lines: &[[u32; 2]],
) -> Result<(), RenderError> {
    check(positions, triangles, lines)?;
    let io = |e| RenderError::Encode(format!("writing OBJ: {e}"));
    for c in comment.lines() {
        writeln!(w, "# {c}").map_err(io)?;
    }
    for p in positions {
        writeln!(w, "v {} {} {}", p[0], p[1], p[2]).map_err(io)?;
    }
    for t in triangles {
        writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).map_err(io)?;
    }
    for l in lines {
        writeln!(w, "l {} {}", l[0] + 1, l[1] + 1).map_err(io)?;
    }
    Ok(())
}

/// Writes an OBJ file at `path` (see [`write_obj_to`]), whole or not at all.
pub fn write_obj(
    path: &Path,
    comment: &str,
    positions: &[[f32; 3]],
    triangles: &[[u32; 3]],
    lines: &[[u32; 2]],
) -> Result<(), RenderError> {
    check(positions, triangles, lines)?;
    write_atomic_with(path, &mut |w: &mut dyn Write| {
        write_obj_to(w, comment, positions, triangles, lines)
    })
}

/// How a PLY file stores its elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyFormat {
    /// `format binary_little_endian 1.0`: f32 coordinates, u8 counts, i32 indices.
    BinaryLittleEndian,
    /// `format ascii 1.0`.
    Ascii,
}

/// Writes a PLY surface: a `vertex` element (float x, y, z), a `face` element (a list of
/// three vertex indices per triangle) and an `edge` element (int vertex1, vertex2) for the
/// lines, which Blender's PLY importer reads as loose edges.
pub fn write_ply_to(
    w: &mut dyn Write,
    format: PlyFormat,
    comment: &str,
    positions: &[[f32; 3]],
    triangles: &[[u32; 3]],
    lines: &[[u32; 2]],
) -> Result<(), RenderError> {
    check(positions, triangles, lines)?;
    let io = |e| RenderError::Encode(format!("writing PLY: {e}"));
    let fmt = match format {
        PlyFormat::BinaryLittleEndian => "binary_little_endian",
        PlyFormat::Ascii => "ascii",
    };
    let mut head = format!("ply\nformat {fmt} 1.0\n");
    for c in comment.lines() {
        head.push_str(&format!("comment {c}\n"));
    }
    head.push_str(&format!(
        "element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
         element face {}\nproperty list uchar int vertex_indices\n\
         element edge {}\nproperty int vertex1\nproperty int vertex2\nend_header\n",
        positions.len(),
        triangles.len(),
        lines.len()
    ));
    w.write_all(head.as_bytes()).map_err(io)?;
    // Indices were checked against the vertex count, which fits an i32 for any real mesh.
    let int = |v: u32| {
        i32::try_from(v)
            .map_err(|_| RenderError::Encode(format!("PLY: vertex index {v} exceeds i32")))
    };
    match format {
        PlyFormat::BinaryLittleEndian => {
            let mut buf = Vec::with_capacity(positions.len() * 12 + triangles.len() * 13);
            for p in positions {
                for c in p {
                    buf.extend_from_slice(&c.to_le_bytes());
                }
            }
            for t in triangles {
                buf.push(3);
                for &v in t {
                    buf.extend_from_slice(&int(v)?.to_le_bytes());
                }
            }
            for l in lines {
                for &v in l {
                    buf.extend_from_slice(&int(v)?.to_le_bytes());
                }
            }
            w.write_all(&buf).map_err(io)?;
        }
        PlyFormat::Ascii => {
            for p in positions {
                writeln!(w, "{} {} {}", p[0], p[1], p[2]).map_err(io)?;
            }
            for t in triangles {
                writeln!(w, "3 {} {} {}", int(t[0])?, int(t[1])?, int(t[2])?).map_err(io)?;
            }
            for l in lines {
                writeln!(w, "{} {}", int(l[0])?, int(l[1])?).map_err(io)?;
            }
        }
    }
    Ok(())
}

/// Writes a PLY file at `path` (see [`write_ply_to`]), whole or not at all.
pub fn write_ply(
    path: &Path,
    format: PlyFormat,
    comment: &str,
    positions: &[[f32; 3]],
    triangles: &[[u32; 3]],
    lines: &[[u32; 2]],
) -> Result<(), RenderError> {
    check(positions, triangles, lines)?;
    write_atomic_with(path, &mut |w: &mut dyn Write| {
        write_ply_to(w, format, comment, positions, triangles, lines)
    })
}

/// Writes a PC2 point cache of `frames` (each the position of every vertex, all of one
/// length): the 32-byte header (`POINTCACHE2\0`, i32 version 1, i32 vertex count, f32 start
/// frame, f32 sampling, i32 frame count), then f32 x, y, z per vertex per frame, all
/// little-endian.
pub fn write_pc2_to(
    w: &mut dyn Write,
    frames: &[&[[f32; 3]]],
    start: f32,
    sampling: f32,
) -> Result<(), RenderError> {
    let n = frames.first().map_or(0, |f| f.len());
    if let Some(k) = frames.iter().position(|f| f.len() != n) {
        return Err(RenderError::InvalidInput(format!(
            "frame {k} has {} vertices but frame 0 has {n}; a point cache needs one vertex count",
            frames[k].len()
        )));
    }
    for (k, f) in frames.iter().enumerate() {
        if let Some(i) = f.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(RenderError::InvalidInput(format!(
                "frame {k}: vertex {i} has a non-finite position {:?}",
                f[i]
            )));
        }
    }
    if !(start.is_finite() && sampling.is_finite() && sampling > 0.0) {
        return Err(RenderError::InvalidInput(format!(
            "PC2 start {start} and sampling {sampling} must be finite, sampling positive"
        )));
    }
    let count = |what: &str, v: usize| {
        i32::try_from(v)
            .map_err(|_| RenderError::InvalidInput(format!("{v} {what} exceed PC2's i32 count")))
    };
    let io = |e| RenderError::Encode(format!("writing PC2: {e}"));
    let mut head = Vec::with_capacity(PC2_HEADER_BYTES);
    head.extend_from_slice(PC2_MAGIC);
    head.extend_from_slice(&PC2_VERSION.to_le_bytes());
    head.extend_from_slice(&count("vertices", n)?.to_le_bytes());
    head.extend_from_slice(&start.to_le_bytes());
    head.extend_from_slice(&sampling.to_le_bytes());
    head.extend_from_slice(&count("frames", frames.len())?.to_le_bytes());
    w.write_all(&head).map_err(io)?;
    let mut buf = Vec::with_capacity(n * 12);
    for f in frames {
        buf.clear();
        for p in f.iter() {
            for c in p {
                buf.extend_from_slice(&c.to_le_bytes());
            }
        }
        w.write_all(&buf).map_err(io)?;
    }
    Ok(())
}

/// Writes a PC2 file at `path` (see [`write_pc2_to`]), whole or not at all.
pub fn write_pc2(
    path: &Path,
    frames: &[&[[f32; 3]]],
    start: f32,
    sampling: f32,
) -> Result<(), RenderError> {
    write_atomic_with(path, &mut |w: &mut dyn Write| {
        write_pc2_to(w, frames, start, sampling)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loose_edges_drop_triangle_sides_and_repeats() {
        let tris = [[0, 1, 2]];
        let edges = [[1, 0], [2, 1], [0, 2], [2, 3], [3, 2], [3, 3], [0, 3]];
        assert_eq!(loose_edges(&edges, &tris), vec![[2, 3], [0, 3]]);
        assert_eq!(loose_edges(&edges[..3], &[]), vec![[1, 0], [2, 1], [0, 2]]);
    }

    #[test]
    fn obj_and_ply_refuse_bad_input() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        let mut out = Vec::new();
        let e = write_obj_to(&mut out, "", &p, &[], &[[0, 2]]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid topology: line 0 refers to vertex 2, but there are only 2 vertices"
        );
        let nan = [[0.0, f32::NAN, 0.0]];
        let e = write_ply_to(&mut out, PlyFormat::Ascii, "", &nan, &[], &[]).unwrap_err();
        assert!(
            e.to_string().contains("vertex 0 has a non-finite position"),
            "{e}"
        );
        let e = write_pc2_to(&mut out, &[&p, &p[..1]], 0.0, 1.0).unwrap_err();
        assert!(
            e.to_string()
                .contains("frame 1 has 1 vertices but frame 0 has 2"),
            "{e}"
        );
    }

    #[test]
    fn binary_ply_has_the_sizes_its_header_says() {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let mut out = Vec::new();
        write_ply_to(
            &mut out,
            PlyFormat::BinaryLittleEndian,
            "c",
            &p,
            &[[0, 1, 2]],
            &[[2, 3]],
        )
        .expect("ply");
        let end = b"end_header\n";
        let at = out
            .windows(end.len())
            .position(|w| w == end)
            .expect("header")
            + end.len();
        let body = &out[at..];
        assert_eq!(body.len(), 4 * 12 + (1 + 12) + 8);
        assert_eq!(body[48], 3);
        assert_eq!(&body[49..53], &0i32.to_le_bytes());
        assert_eq!(&body[61..65], &2i32.to_le_bytes());
        assert_eq!(&body[65..69], &3i32.to_le_bytes());
        assert_eq!(&body[12..16], &1.0f32.to_le_bytes(), "vertex 1 x");
    }
}
