//! Batch calls: one Rust call per row of `(N, n)` inputs, on all cores, GIL released.
//!
//! [`run`] copies nothing itself: the inputs arrive as owned row-major buffers (see
//! [`crate::conversion::rows`]), the output is one owned buffer that becomes the numpy
//! result without a copy. Between the two, the GIL is released (`py.detach`) and rayon
//! splits the rows over its pool (all cores; `RAYON_NUM_THREADS` overrides). Each rayon
//! job gets its own [`Workspace`] (`map_init`), so no two threads ever share scratch and
//! the rows are computed by exactly the per-call code path: batch results equal per-call
//! results bit for bit.
//!
//! Errors: every row runs (an error does not stop the others); the error of the lowest
//! failing row is raised, its message prefixed `row {i}: `.

use lwa4_kin::{KinError, Robot, Workspace};
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::error;

/// Rows per rayon task at least: one row costs ~0.1–2 µs, so smaller tasks would cost
/// more in scheduling than they compute.
const MIN_ROWS_PER_TASK: usize = 32;

/// Runs `f(robot, ws, inputs_of_row_i, output_of_row_i)` for every row `i < n_rows`,
/// with one [`Workspace`] per rayon task.
///
/// `inputs[k] = (data, width)`: row `i` of input `k` is `data[i·width .. (i+1)·width]`.
/// Each row writes `out_width ≥ 1` values.
pub fn run<const K: usize, F>(
    py: Python<'_>,
    robot: &Robot,
    n_rows: usize,
    inputs: [(&[f64], usize); K],
    out_width: usize,
    f: F,
) -> PyResult<Vec<f64>>
where
    F: Fn(&Robot, &mut Workspace, [&[f64]; K], &mut [f64]) -> Result<(), KinError> + Sync + Send,
{
    run_with(
        py,
        n_rows,
        inputs,
        out_width,
        || Workspace::new(robot),
        |ws, row, o| f(robot, ws, row, o),
        error::kin_err_at,
    )
}

/// The general form of [`run`], for any per-task scratch `W` (a controller's or a
/// simulator's workspace) and any error type `E`, mapped to Python by `err(e, row)`.
pub fn run_with<const K: usize, W, E, I, F>(
    py: Python<'_>,
    n_rows: usize,
    inputs: [(&[f64], usize); K],
    out_width: usize,
    init: I,
    f: F,
    err: fn(E, usize) -> PyErr,
) -> PyResult<Vec<f64>>
where
    I: Fn() -> W + Sync + Send,
    F: Fn(&mut W, [&[f64]; K], &mut [f64]) -> Result<(), E> + Sync + Send,
    E: Send,
{
    let out_width = out_width.max(1);
    let mut out = vec![0.0; n_rows * out_width];
    let failure = py.detach(|| {
        out.par_chunks_mut(out_width)
            .enumerate()
            .with_min_len(MIN_ROWS_PER_TASK)
            .map_init(&init, |ws, (i, o)| {
                let row = inputs.map(|(data, w)| &data[i * w..(i + 1) * w]);
                f(ws, row, o).map_err(|e| (i, e))
            })
            .filter_map(Result::err)
            .min_by_key(|(i, _)| *i)
    });
    match failure {
        Some((i, e)) => Err(err(e, i)),
        None => Ok(out),
    }
}
