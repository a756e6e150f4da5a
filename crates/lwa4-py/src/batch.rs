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
//! failing row is raised, its message prefixed `row {i}: `. An output (or input copy)
//! above [`MAX_BUFFER_BYTES`], or one the system cannot give, raises `MemoryError`; a
//! batch of [`INTERRUPTIBLE_ROWS`] rows or more stops on Ctrl-C with `KeyboardInterrupt`.

use std::sync::atomic::{AtomicBool, Ordering};

use lwa4_kin::{KinError, Robot, Workspace};
use pyo3::exceptions::PyMemoryError;
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::error;
use crate::interrupt::interruptible;

/// Batches of at least this many rows check for Ctrl-C ([`interruptible`]).
pub const INTERRUPTIBLE_ROWS: usize = 10_000;

/// The largest buffer one call allocates for its input copies or its output: 8 GiB
/// (10⁹ floats, e.g. 2.4·10⁷ rows of a 6×7 Jacobian). A larger one raises `MemoryError`
/// before anything is allocated (the machine could not hold it, or would swap); a
/// smaller one that the system refuses raises `MemoryError` too, never an abort.
pub const MAX_BUFFER_BYTES: usize = 8 << 30;

/// A zeroed buffer of `len` floats (`None`: the size overflowed), or `MemoryError`
/// naming `what` and the size when it is above [`MAX_BUFFER_BYTES`] or cannot be had.
///
/// The memory comes zeroed from the allocator (`calloc`: for a large buffer, pages the
/// system zeroes when they are first touched), not by a serial pass over it: a batch's
/// output is then first written by the parallel, interruptible rows, and a 1-GB output
/// costs no second of zero-filling before Ctrl-C can stop the call.
pub fn zeros(len: Option<usize>, what: &str) -> PyResult<Vec<f64>> {
    let bytes = check_size(len, what)?;
    let len = bytes / 8;
    if len == 0 {
        return Ok(Vec::new());
    }
    let layout = std::alloc::Layout::array::<f64>(len)
        .map_err(|_| PyMemoryError::new_err(format!("{what} is too large to address")))?;
    // SAFETY: `layout` has a non-zero size; a null pointer (refused) is an error, not
    // dereferenced; a non-null one is `len` zeroed, properly aligned f64s (0.0 is all zero
    // bits) from the global allocator with exactly this layout, which is what
    // `Vec::from_raw_parts` needs to own and later free it.
    unsafe {
        let ptr = std::alloc::alloc_zeroed(layout).cast::<f64>();
        if ptr.is_null() {
            return Err(PyMemoryError::new_err(format!("{what}: cannot allocate {bytes} bytes")));
        }
        advise_huge_pages(ptr.cast(), bytes);
        Ok(Vec::from_raw_parts(ptr, len, len))
    }
}

/// Buffers from this size on (one x86-64 huge page) are backed by transparent huge pages
/// where the system offers them (numpy advises the same for its own arrays from 4 MiB).
pub const HUGE_PAGE_BYTES: usize = 2 << 20;

/// Asks Linux to back the whole 2-MiB pages inside `[ptr, ptr + bytes)` by transparent
/// huge pages (`madvise(MADV_HUGEPAGE)`), for a fresh buffer of at least
/// [`HUGE_PAGE_BYTES`] that nothing has touched yet.
///
/// Why: a large `calloc` is a fresh `mmap`, whose pages the kernel maps and zeroes one
/// 4-KiB page at a time when first written. For `mass_matrix_batch` (392 bytes a row on
/// the 7-DOF arm) those faults and the unmapping cost about 230 ns a row, as much as half
/// the computation, measured by `perf` at N = 10⁵ (a third of the CPU time in the
/// kernel); with huge pages there is one fault per 2 MiB. Advice only: the memory stays
/// zeroed and owned by the allocator, and a refusal (huge pages disabled, another OS)
/// changes nothing but the speed.
#[inline]
fn advise_huge_pages(ptr: *mut u8, bytes: usize) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        if bytes < HUGE_PAGE_BYTES {
            return;
        }
        let start = (ptr as usize).next_multiple_of(HUGE);
        let end = (ptr as usize + bytes) / HUGE * HUGE;
        if end > start {
            // SAFETY: `[start, end)` lies inside the allocation just made (rounded inwards
            // to whole huge pages); MADV_HUGEPAGE only changes how the kernel backs those
            // pages, never their contents, and its result is advice we may ignore.
            unsafe {
                libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (ptr, bytes);
}

/// `MemoryError` naming `what` when `len` floats (`None`: the size overflowed) are more
/// than [`MAX_BUFFER_BYTES`]; returns the size in bytes.
pub fn check_size(len: Option<usize>, what: &str) -> PyResult<usize> {
    match len.and_then(|n| n.checked_mul(8)) {
        Some(b) if b <= MAX_BUFFER_BYTES => Ok(b),
        Some(b) => Err(PyMemoryError::new_err(format!(
            "{what} needs {b} bytes, more than the limit of {MAX_BUFFER_BYTES} (8 GiB): split the batch"
        ))),
        None => Err(PyMemoryError::new_err(format!("{what} is too large to address"))),
    }
}

/// An empty buffer with room for exactly `len` floats ([`zeros`], same errors).
pub fn reserve(len: Option<usize>, what: &str) -> PyResult<Vec<f64>> {
    let bytes = check_size(len, what)?;
    let mut v = Vec::new();
    v.try_reserve_exact(bytes / 8)
        .map_err(|_| PyMemoryError::new_err(format!("{what}: cannot allocate {bytes} bytes")))?;
    Ok(v)
}

/// Rows per rayon task at least: one row costs ~0.1–2 µs, so smaller tasks would cost
/// more in scheduling than they compute.
const MIN_ROWS_PER_TASK: usize = 32;

/// Rows per rayon task for a batch of `n_rows`: at least [`MIN_ROWS_PER_TASK`], and at
/// most [`TASKS_PER_THREAD`] tasks per pool thread. Each task builds its own scratch
/// (`map_init`: a [`Workspace`] is some 25 allocations), and rayon's adaptive splitting
/// splits again each time a thread steals, down to the minimum size; eight tasks a thread
/// still let a thread that the system slows leave work to the other.
fn min_rows_per_task(n_rows: usize) -> usize {
    let tasks = TASKS_PER_THREAD * rayon::current_num_threads().max(1);
    n_rows.div_ceil(tasks).max(MIN_ROWS_PER_TASK)
}

/// See [`min_rows_per_task`].
const TASKS_PER_THREAD: usize = 8;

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
    let mut out = zeros(n_rows.checked_mul(out_width), "the batch output")?;
    let mut compute = |stop: &AtomicBool| {
        out.par_chunks_mut(out_width)
            .enumerate()
            .with_min_len(min_rows_per_task(n_rows))
            .map_init(&init, |ws, (i, o)| {
                // Interrupted (Ctrl-C): the remaining rows are skipped, the result dropped.
                if stop.load(Ordering::Relaxed) {
                    return Ok(());
                }
                let row = inputs.map(|(data, w)| &data[i * w..(i + 1) * w]);
                f(ws, row, o).map_err(|e| (i, e))
            })
            .filter_map(Result::err)
            .min_by_key(|(i, _)| *i)
    };
    // A large batch runs where Ctrl-C can stop it (a helper thread costs ~30 µs, so small
    // ones run on this thread).
    let failure = if n_rows >= INTERRUPTIBLE_ROWS {
        interruptible(py, compute)?
    } else {
        py.detach(|| compute(&AtomicBool::new(false)))
    };
    match failure {
        Some((i, e)) => Err(err(e, i)),
        None => Ok(out),
    }
}
