//! Checked conversions of NumPy inputs: index lists, (N, 3) rows, columns, mesh elements.

use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;

/// Particle indices checked against `n`.
pub fn indices(list: &[i64], n: usize, what: &str) -> PyResult<Vec<u32>> {
    list.iter()
        .map(|&i| {
            if i >= 0 && (i as usize) < n {
                Ok(i as u32)
            } else {
                Err(PyIndexError::new_err(format!(
                    "{what}: particle index {i} is out of range (there are {n} particles)"
                )))
            }
        })
        .collect()
}

/// A ValueError unless every value is finite and `ok`.
pub fn check_all(values: &[f64], what: &str, rule: &str, ok: impl Fn(f64) -> bool) -> PyResult<()> {
    match values.iter().position(|&x| !(x.is_finite() && ok(x))) {
        None => Ok(()),
        Some(i) => Err(PyValueError::new_err(format!(
            "{what}: must be {rule}; entry {i} is {}",
            values[i]
        ))),
    }
}

/// A (N, 3) float array as rows, checked finite.
pub fn rows(a: &PyReadonlyArray2<f64>, n: Option<usize>, what: &str) -> PyResult<Vec<[f64; 3]>> {
    let a = a.as_array();
    let (r, c) = a.dim();
    if c != 3 || n.is_some_and(|n| n != r) {
        let want = n.map_or("N".to_string(), |n| n.to_string());
        return Err(PyValueError::new_err(format!(
            "{what}: expected an array of shape ({want}, 3), got ({r}, {c})"
        )));
    }
    let out: Vec<[f64; 3]> = a.rows().into_iter().map(|p| [p[0], p[1], p[2]]).collect();
    if let Some(i) = out.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(PyValueError::new_err(format!(
            "{what}: row {i} is not finite: {:?}",
            out[i]
        )));
    }
    Ok(out)
}

/// A 1-D array of length `n` as a vector.
pub fn column<T: numpy::Element + Copy>(
    a: &PyReadonlyArray1<T>,
    n: usize,
    what: &str,
) -> PyResult<Vec<T>> {
    let a = a.as_array();
    if a.len() != n {
        return Err(PyValueError::new_err(format!(
            "{what}: expected {n} values (one per row), got {}",
            a.len()
        )));
    }
    Ok(a.iter().copied().collect())
}

/// Index triples or quadruples of a mesh, checked against `n` vertices.
pub fn elements<const K: usize>(
    a: &PyReadonlyArray2<i64>,
    n: usize,
    what: &str,
) -> PyResult<Vec<[u32; K]>> {
    let a = a.as_array();
    if a.ncols() != K && a.nrows() > 0 {
        return Err(PyValueError::new_err(format!(
            "{what}: expected an array of shape (M, {K}), got ({}, {})",
            a.nrows(),
            a.ncols()
        )));
    }
    a.rows()
        .into_iter()
        .map(|r| {
            let v = indices(&r.to_vec(), n, what)?;
            let mut out = [0u32; K];
            out.copy_from_slice(&v);
            Ok(out)
        })
        .collect()
}
