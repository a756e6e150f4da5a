//! Arrays: numpy ↔ nalgebra and slices, reading inputs and writing outputs.
//!
//! # Inputs
//!
//! Every array argument goes through [`float_array`]: a C- or F-ordered `float64` array
//! is used as is (no copy); any other real-number array (`int64`, `int32`, `uint8`,
//! `float32`, big-endian `>f8`, ...) and any nested list or tuple of numbers is converted
//! to `float64` here (numpy 0.30's extraction does not convert `int64` for us). Strings,
//! complex numbers, booleans, objects and ragged lists raise `lwa4.InputError`.
//!
//! Shapes are then checked by [`vector`] (per-call inputs, `(n,)`) and [`rows`] (batch
//! inputs, `(N, n)`), whose messages say what was expected and what arrived, e.g.
//! `q: expected shape (7,), got (3, 2)`. Per-call inputs are checked for NaN by the
//! `lwa4_kin` call itself; batch inputs are checked here, so that the message names the
//! row and column (`q[3, 2] is not finite (nan)`).
//!
//! # Outputs
//!
//! New C-ordered `float64` arrays. nalgebra stores matrices column-major; they are
//! copied element by element into row-major numpy arrays, so `out[r, c]` is `m[(r, c)]`.

use lwa4_kin::math::{Iso3, Mat3, Vec3};
use nalgebra::{Dim, Matrix, RawStorage};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{
    IntoPyArray, PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArray, PyUntypedArrayMethods,
};
use numpy::{PyArray, PyArrayDescrMethods};
use pyo3::prelude::*;
use pyo3::types::PyBool;

use super::type_name;
use crate::error;

/// Formats a shape the way numpy prints it: `(7,)`, `(3, 2)`, `()`.
pub fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// Reads any array-like of real numbers as a `float64` numpy array (see the module docs).
pub fn float_array<'py>(ob: &Bound<'py, PyAny>, what: &str) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    // Fast path: already float64 in native byte order.
    if let Ok(a) = ob.cast::<PyArrayDyn<f64>>() {
        return a.try_readonly().map_err(|e| error::input(format!("{what}: {e}")));
    }
    let py = ob.py();
    let arr = if ob.cast::<PyUntypedArray>().is_ok() {
        ob.clone()
    } else {
        if ob.is_instance_of::<PyBool>() {
            return Err(error::input(format!("{what}: expected numbers, got a bool")));
        }
        py.import("numpy")?
            .call_method1("asarray", (ob,))
            .map_err(|e| error::input(format!("{what}: cannot read {} as an array of numbers ({e})", type_name(ob))))?
    };
    let untyped = arr
        .cast::<PyUntypedArray>()
        .map_err(|_| error::input(format!("{what}: cannot read {} as an array of numbers", type_name(ob))))?;
    let dtype = untyped.dtype();
    match dtype.kind() {
        b'i' | b'u' | b'f' => {}
        _ => {
            return Err(error::input(format!(
                "{what}: expected an array of real numbers, got dtype {}",
                dtype.str().map(|s| s.to_string()).unwrap_or_else(|_| "?".into())
            )));
        }
    }
    let converted = arr.call_method1("astype", ("float64",))?;
    let a = converted.cast_into::<PyArrayDyn<f64>>().map_err(|e| error::input(format!("{what}: {e}")))?;
    a.try_readonly().map_err(|e| error::input(format!("{what}: {e}")))
}

/// A 1-D input of fixed length, borrowed from numpy when it is contiguous.
pub enum Vector<'py> {
    /// The caller's (or a converted) contiguous array.
    Borrowed(PyReadonlyArrayDyn<'py, f64>),
    /// A copy of a strided view.
    Owned(Vec<f64>),
}

impl Vector<'_> {
    /// The elements.
    pub fn as_slice(&self) -> &[f64] {
        match self {
            // Contiguity was checked when the value was built.
            Vector::Borrowed(a) => a.as_slice().unwrap_or(&[]),
            Vector::Owned(v) => v,
        }
    }
}

/// Reads a 1-D input of length `n`: `what: expected shape (n,), got (...)` otherwise.
pub fn vector<'py>(ob: &Bound<'py, PyAny>, what: &str, n: usize) -> PyResult<Vector<'py>> {
    let a = float_array(ob, what)?;
    let shape = a.shape();
    if shape.len() != 1 || shape[0] != n {
        return Err(error::dimension(format!("{what}: expected shape ({n},), got {}", shape_str(shape))));
    }
    if a.as_slice().is_ok() {
        Ok(Vector::Borrowed(a))
    } else {
        Ok(Vector::Owned(a.as_array().iter().copied().collect()))
    }
}

/// Reads a 3-vector (a point, a direction, an offset, gravity).
pub fn vec3(ob: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec3> {
    match *vector(ob, what, 3)?.as_slice() {
        [x, y, z] => Ok(Vec3::new(x, y, z)),
        _ => Err(error::dimension(format!("{what}: expected 3 elements"))),
    }
}

/// Reads a 3×3 matrix.
pub fn mat3(ob: &Bound<'_, PyAny>, what: &str) -> PyResult<Mat3> {
    let a = float_array(ob, what)?;
    let shape = a.shape();
    if shape != [3, 3] {
        return Err(error::dimension(format!("{what}: expected shape (3, 3), got {}", shape_str(shape))));
    }
    let v = a.as_array();
    Ok(Mat3::from_fn(|r, c| v[[r, c]]))
}

/// Reads an `(N, n)` batch input into an owned row-major buffer (safe to use with the GIL
/// released: nothing another Python thread does to the caller's array can reach it),
/// rejecting NaN and infinities with their row and column. Returns `(N, data)`.
///
/// `rows_like` gives the `N` of an earlier argument of the same call, which this one must
/// match.
///
/// `out_width`: the values per row of the call's output; a batch whose output would pass
/// [`crate::batch::MAX_BUFFER_BYTES`] raises `MemoryError` before anything is copied.
pub fn rows(
    ob: &Bound<'_, PyAny>,
    what: &str,
    n: usize,
    rows_like: Option<(&str, usize)>,
    out_width: usize,
) -> PyResult<(usize, Vec<f64>)> {
    let a = float_array(ob, what)?;
    let shape = a.shape();
    let expected = match rows_like {
        Some((_, m)) => format!("({m}, {n})"),
        None => format!("(N, {n})"),
    };
    if shape.len() != 2 || shape[1] != n || rows_like.is_some_and(|(_, m)| m != shape[0]) {
        let like = rows_like.map(|(other, _)| format!(" (as many rows as {other})")).unwrap_or_default();
        return Err(error::dimension(format!("{what}: expected shape {expected}{like}, got {}", shape_str(shape))));
    }
    let rows = shape[0];
    crate::batch::check_size(rows.checked_mul(out_width.max(1)), "the batch output")?;
    // Fallible: a broadcast view of 56 bytes can stand for 10⁸ rows (MemoryError, not an abort).
    let mut data = crate::batch::reserve(rows.checked_mul(n), &format!("the copy of {what}"))?;
    match a.as_slice() {
        Ok(s) if a.is_c_contiguous() => data.extend_from_slice(s),
        _ => data.extend(a.as_array().iter().copied()),
    }
    if let Some(i) = data.iter().position(|x| !x.is_finite()) {
        return Err(error::non_finite(format!("{what}[{}, {}] is not finite ({})", i / n, i % n, data[i])));
    }
    Ok((rows, data))
}

/// Reads the `K` `(N, n)` inputs of one batch call, in order, by [`rows`]: the first
/// sets `N` and every later one must have as many rows (its message names the first);
/// `out_width` values per row of output (checked against the buffer limit first).
/// Returns `(N, data)`.
pub fn rows_all<const K: usize>(
    inputs: [(&Bound<'_, PyAny>, &str); K],
    n: usize,
    out_width: usize,
) -> PyResult<(usize, [Vec<f64>; K])> {
    let mut out: [Vec<f64>; K] = std::array::from_fn(|_| Vec::new());
    let mut rows_n = 0;
    for (k, (ob, what)) in inputs.iter().enumerate() {
        let like = if k == 0 { None } else { Some((inputs[0].1, rows_n)) };
        let (m, data) = rows(ob, what, n, like, out_width)?;
        rows_n = m;
        out[k] = data;
    }
    Ok((rows_n, out))
}

/// A new 1-D array holding `s`.
pub fn vec_out<'py>(py: Python<'py>, s: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, s)
}

/// Copies a (column-major) nalgebra matrix into a row-major slice of `nrows · ncols`.
pub fn write_matrix<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>, out: &mut [f64]) {
    let cols = m.ncols();
    for r in 0..m.nrows() {
        for c in 0..cols {
            out[r * cols + c] = m[(r, c)];
        }
    }
}

/// A pose as a row-major 4×4 homogeneous matrix, written into `out` (16 elements).
pub fn write_pose(iso: &Iso3, out: &mut [f64]) {
    write_matrix(&iso.to_homogeneous(), out);
}

/// A new `(nrows, ncols)` C-ordered array holding the matrix `m`.
pub fn mat_out<'py, R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    py: Python<'py>,
    m: &Matrix<f64, R, C, S>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    array_with(py, &[m.nrows(), m.ncols()], |out| write_matrix(m, out))
}

/// Wraps a row-major buffer as a numpy array of shape `shape`, without copying.
pub fn array_out<'py>(py: Python<'py>, shape: &[usize], data: Vec<f64>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let a = ArrayD::from_shape_vec(IxDyn(shape), data)
        .map_err(|e| error::dimension(format!("internal: output of shape {}: {e}", shape_str(shape))))?;
    Ok(a.into_pyarray(py))
}

/// A new array of shape `shape` filled by `fill` (which must write every element).
pub fn array_with<'py>(
    py: Python<'py>,
    shape: &[usize],
    fill: impl FnOnce(&mut [f64]),
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let arr = PyArray::<f64, IxDyn>::zeros(py, IxDyn(shape), false);
    {
        // SAFETY: `arr` was just created here and no other reference to it exists yet, so
        // this mutable view aliases nothing; a fresh C-ordered array is contiguous.
        let s = unsafe { arr.as_slice_mut() }
            .map_err(|e| error::dimension(format!("internal: output of shape {}: {e}", shape_str(shape))))?;
        fill(s);
    }
    Ok(arr)
}

/// Reads an `(N, 3)` array of points (N ≥ 0).
pub fn points(ob: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Vec3>> {
    let a = float_array(ob, what)?;
    let shape = a.shape();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(error::dimension(format!("{what}: expected shape (N, 3), got {}", shape_str(shape))));
    }
    let v = a.as_array();
    Ok((0..shape[0]).map(|i| Vec3::new(v[[i, 0]], v[[i, 1]], v[[i, 2]])).collect())
}

/// Reads a 1-D array of any length.
pub fn any_vector(ob: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let a = float_array(ob, what)?;
    let shape = a.shape();
    if shape.len() != 1 {
        return Err(error::dimension(format!("{what}: expected shape (k,), got {}", shape_str(shape))));
    }
    Ok(a.as_array().iter().copied().collect())
}

/// Points `(N, 3)` as a new array.
pub fn points_out<'py>(py: Python<'py>, p: &[Vec3]) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    array_with(py, &[p.len(), 3], |out| {
        for (o, x) in out.chunks_exact_mut(3).zip(p) {
            o.copy_from_slice(x.as_slice());
        }
    })
}

/// Checks a result computed in the binding (not by a checked `lwa4_kin` call, which checks
/// its own) before it is handed to Python: every value finite, else `lwa4.NonFiniteError`
/// `{what}[i] overflowed to inf: ...`. One pass over the output.
pub fn finite_out(what: &str, v: &[f64]) -> PyResult<()> {
    if v.iter().all(|x| x.is_finite()) {
        return Ok(());
    }
    let i = v.iter().position(|x| !x.is_finite()).unwrap_or(0);
    Err(error::non_finite(format!("{what}[{i}] overflowed to {}: the inputs are too large for f64 arithmetic", v[i])))
}

/// A time argument `t` (s) is finite, else `lwa4.NonFiniteError` (as `Trajectory.sample`).
pub fn finite_time(t: f64) -> PyResult<()> {
    if !t.is_finite() {
        return Err(error::non_finite(format!("t is not finite ({t})")));
    }
    Ok(())
}
