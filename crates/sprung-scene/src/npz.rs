//! A NumPy `.npz` writer: a zip of `.npy` arrays, stored (not compressed) with a fixed
//! timestamp so that the same arrays always give the same bytes.

use std::io::{Seek, Write};

/// Element type of an array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dtype {
    /// Little-endian f32, `<f4`.
    F32,
    /// Little-endian f64, `<f8`.
    F64,
}

/// One named array: shape and values (written in `dtype`).
pub struct Array<'a> {
    /// Name in the archive, without `.npy`.
    pub name: &'a str,
    /// Shape, C order.
    pub shape: Vec<usize>,
    /// Values, row-major.
    pub data: &'a [f64],
    /// What to store them as.
    pub dtype: Dtype,
}

/// The `.npy` (version 1.0) header for `dtype` and `shape`, padded to 64 bytes.
fn npy_header(dtype: Dtype, shape: &[usize]) -> Vec<u8> {
    let descr = match dtype {
        Dtype::F32 => "<f4",
        Dtype::F64 => "<f8",
    };
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_txt = if shape.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut dict =
        format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_txt}, }}");
    let unpadded = 10 + dict.len() + 1;
    dict.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    dict.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

/// Writes the arrays as an `.npz` archive.
pub fn write_npz<W: Write + Seek>(out: W, arrays: &[Array]) -> std::io::Result<()> {
    let mut zip = zip::ZipWriter::new(out);
    for a in arrays {
        let count: usize = a.shape.iter().product();
        if count != a.data.len() {
            return Err(std::io::Error::other(format!(
                "array '{}' has {} values but shape {:?} needs {count}",
                a.name,
                a.data.len(),
                a.shape
            )));
        }
        let bytes = count * if a.dtype == Dtype::F32 { 4 } else { 8 } + 128;
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored)
            .last_modified_time(zip::DateTime::default())
            .unix_permissions(0o644)
            .large_file(bytes as u64 >= u32::MAX as u64);
        zip.start_file(format!("{}.npy", a.name), options)
            .map_err(std::io::Error::other)?;
        zip.write_all(&npy_header(a.dtype, &a.shape))?;
        let mut buf = Vec::with_capacity(64 * 1024);
        for chunk in a.data.chunks(8192) {
            buf.clear();
            match a.dtype {
                Dtype::F32 => chunk
                    .iter()
                    .for_each(|&x| buf.extend_from_slice(&(x as f32).to_le_bytes())),
                Dtype::F64 => chunk
                    .iter()
                    .for_each(|&x| buf.extend_from_slice(&x.to_le_bytes())),
            }
            zip.write_all(&buf)?;
        }
    }
    zip.finish().map_err(std::io::Error::other)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_aligned_and_names_the_shape() {
        let h = npy_header(Dtype::F64, &[3, 4, 3]);
        assert_eq!(h.len() % 64, 0);
        let text = String::from_utf8_lossy(&h[10..]);
        assert!(text.contains("'shape': (3, 4, 3)"), "{text}");
        assert!(String::from_utf8_lossy(&npy_header(Dtype::F32, &[5])[10..]).contains("(5,)"));
    }

    #[test]
    fn same_arrays_same_bytes_and_shape_mismatch_errors() {
        let data = [1.0, 2.0, 3.0];
        let write = || {
            let mut c = std::io::Cursor::new(Vec::new());
            write_npz(
                &mut c,
                &[Array {
                    name: "t",
                    shape: vec![3],
                    data: &data,
                    dtype: Dtype::F64,
                }],
            )
            .unwrap();
            c.into_inner()
        };
        assert_eq!(write(), write());
        let mut c = std::io::Cursor::new(Vec::new());
        let err = write_npz(
            &mut c,
            &[Array {
                name: "x",
                shape: vec![2],
                data: &data,
                dtype: Dtype::F64,
            }],
        );
        assert!(
            err.unwrap_err()
                .to_string()
                .contains("has 3 values but shape [2]")
        );
    }
}
