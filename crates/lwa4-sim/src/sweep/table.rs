//! The table of a sweep: one row per run, its inputs (one column per axis), its metrics
//! ([`METRICS`], scalar columns of [`Metrics`]) and its error.
//!
//! CSV, with a header line `index,<axes…>,<metrics…>,error`. Numbers are written in
//! Rust's shortest round-trip form (`f64::from_str` reads back the same bits; `NaN`,
//! `inf`, `-inf` as such: pandas reads them too); a metric a run does not define (no
//! obstacles: no clearance) is `NaN`; a failed run has `NaN` metrics and its error's one
//! line in `error` (empty for a run that succeeded). An input is written as its JSON text,
//! except a string, which is written as it is. Fields holding `,`, `"` or a line break
//! are quoted, `"` doubled (RFC 4180).

use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;

use crate::error::{Result, SimError};
use crate::metrics::Metrics;

/// Reads one metric column off a run's [`Metrics`].
pub type MetricFn = fn(&Metrics) -> f64;

/// The metric columns of a sweep table, in order: name and how to read it off a run's
/// [`Metrics`]. Names are `metrics.json`'s keys, dotted into nested values.
pub const METRICS: [(&str, MetricFn); 27] = [
    ("max_abs_error_m.norm", |m| m.max_abs_error_m.norm),
    ("max_abs_error_m.x", |m| m.max_abs_error_m.x),
    ("max_abs_error_m.y", |m| m.max_abs_error_m.y),
    ("max_abs_error_m.z", |m| m.max_abs_error_m.z),
    ("rms_error_m.norm", |m| m.rms_error_m.norm),
    ("max_joint_speed.overall", |m| m.max_joint_speed.overall),
    ("max_abs_torque.overall", |m| m.max_abs_torque.overall),
    ("manipulability_min", |m| m.manipulability_min),
    ("manipulability_mean", |m| m.manipulability_mean),
    ("impact_index_mean", |m| m.impact_index_mean),
    ("objective_mean", |m| m.objective_mean.unwrap_or(f64::NAN)),
    ("subtask_error_max", |m| m.subtask_error_max),
    ("subtask_error_mean", |m| m.subtask_error_mean),
    ("joint_drift", |m| m.joint_drift),
    ("min_clearance_m", |m| m.min_clearance_m.unwrap_or(f64::NAN)),
    ("limit_violations.position.steps", |m| m.limit_violations.position.steps as f64),
    ("limit_violations.velocity.steps", |m| m.limit_violations.velocity.steps as f64),
    ("limit_violations.effort.steps", |m| m.limit_violations.effort.steps as f64),
    // Enforced limits only (NaN otherwise): how far and how long the task was scaled.
    ("enforced_limits.task_scale_min", |m| m.enforced_limits.as_ref().map_or(f64::NAN, |e| e.task_scale_min)),
    ("enforced_limits.task_scale_mean", |m| m.enforced_limits.as_ref().map_or(f64::NAN, |e| e.task_scale_mean)),
    ("enforced_limits.task_scaled_time_s", |m| m.enforced_limits.as_ref().map_or(f64::NAN, |e| e.task_scaled_time_s)),
    ("steps", |m| m.steps as f64),
    ("evaluations", |m| m.evaluations as f64),
    ("sim_time_s", |m| m.sim_time_s),
    ("wall_time_s", |m| m.wall_time_s),
    ("us_per_step", |m| if m.steps > 0 { m.wall_time_s / m.steps as f64 * 1e6 } else { f64::NAN }),
    // The controller's own cost: its stage time over its evaluations (`sim.stage_timers`
    // on; NaN otherwise).
    ("us_per_control", |m| match m.stage_times_s {
        Some(st) if m.control_evaluations > 0 => st.control / m.control_evaluations as f64 * 1e6,
        _ => f64::NAN,
    }),
];

/// The metric columns that are wall-clock times: the only ones that differ between two
/// executions of the same sweep.
pub const TIMING: [&str; 3] = ["wall_time_s", "us_per_step", "us_per_control"];

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The run's index in the sweep.
    pub index: usize,
    /// The value of every axis.
    pub inputs: Vec<Value>,
    /// Every metric of [`METRICS`], in order (all NaN for a failed run).
    pub metrics: Vec<f64>,
    /// Why the run failed (None: it ran to its end).
    pub error: Option<String>,
}

impl Row {
    /// The row of a run that ran to its end.
    pub fn of_metrics(index: usize, inputs: Vec<Value>, m: &Metrics) -> Row {
        Row { index, inputs, metrics: METRICS.iter().map(|(_, f)| f(m)).collect(), error: None }
    }

    /// The row of a run that failed with `error`.
    pub fn failed(index: usize, inputs: Vec<Value>, error: String) -> Row {
        let error = error.split_whitespace().collect::<Vec<_>>().join(" ");
        Row { index, inputs, metrics: vec![f64::NAN; METRICS.len()], error: Some(error) }
    }

    /// The value of metric `name` (None: no such metric).
    pub fn metric(&self, name: &str) -> Option<f64> {
        METRICS.iter().position(|(n, _)| *n == name).map(|k| self.metrics[k])
    }

    /// Bitwise equal, the timing columns ([`TIMING`]) aside.
    pub fn same_result(&self, other: &Row) -> bool {
        self.index == other.index
            && self.inputs == other.inputs
            && self.error == other.error
            && METRICS
                .iter()
                .zip(self.metrics.iter().zip(&other.metrics))
                .all(|((name, _), (a, b))| TIMING.contains(name) || a.to_bits() == b.to_bits())
    }
}

fn field(out: &mut String, text: &str) {
    if text.contains([',', '"', '\n', '\r']) {
        out.push('"');
        out.push_str(&text.replace('"', "\"\""));
        out.push('"');
    } else {
        out.push_str(text);
    }
}

/// An input cell: a string as it is, any other value as JSON.
fn input_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The header line (without the line break) for the input `columns`.
pub fn header(columns: &[String]) -> String {
    let mut out = String::from("index");
    for c in columns.iter().map(String::as_str).chain(METRICS.iter().map(|(n, _)| *n)).chain(["error"]) {
        out.push(',');
        field(&mut out, c);
    }
    out
}

/// The CSV line of `row` (without the line break).
pub fn line(row: &Row) -> String {
    let mut out = row.index.to_string();
    for v in &row.inputs {
        out.push(',');
        field(&mut out, &input_text(v));
    }
    for x in &row.metrics {
        let _ = write!(out, ",{x:?}");
    }
    out.push(',');
    field(&mut out, row.error.as_deref().unwrap_or(""));
    out
}

/// The whole table: header and one line per row, each ending in a line break.
pub fn csv(columns: &[String], rows: &[Row]) -> String {
    let mut out = header(columns);
    out.push('\n');
    for r in rows {
        out.push_str(&line(r));
        out.push('\n');
    }
    out
}

/// Splits CSV text into records of fields (RFC 4180 quoting).
fn records(text: &str) -> std::result::Result<Vec<Vec<String>>, String> {
    let mut out = Vec::new();
    let (mut record, mut cell) = (Vec::new(), String::new());
    let mut chars = text.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                cell.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => cell.push(c),
            (false, '"') if cell.is_empty() => quoted = true,
            (false, ',') => record.push(std::mem::take(&mut cell)),
            (false, '\n') => {
                record.push(std::mem::take(&mut cell));
                out.push(std::mem::take(&mut record));
            }
            (false, '\r') => {}
            (false, c) => cell.push(c),
        }
    }
    if quoted {
        return Err("unterminated quoted field".into());
    }
    if !cell.is_empty() || !record.is_empty() {
        return Err("the last line has no line break (a partly written file)".into());
    }
    Ok(out)
}

/// Reads a table written by [`csv`] for the input `columns`; `what` names it in errors.
pub fn parse(text: &str, columns: &[String], what: &str) -> Result<Vec<Row>> {
    let bad = |reason: String| SimError::Parse { what: what.to_string(), reason };
    let recs = records(text).map_err(bad)?;
    let expect = header(columns);
    let Some((head, body)) = recs.split_first() else { return Err(bad("empty file".into())) };
    let mut got = String::new();
    for (i, h) in head.iter().enumerate() {
        if i > 0 {
            got.push(',');
        }
        field(&mut got, h);
    }
    if got != expect {
        return Err(bad(format!("header '{got}' is not this sweep's '{expect}'")));
    }
    let width = 2 + columns.len() + METRICS.len();
    body.iter()
        .enumerate()
        .map(|(k, rec)| {
            if rec.len() != width {
                return Err(bad(format!("line {}: {} fields, expected {width}", k + 2, rec.len())));
            }
            let index = rec[0].parse().map_err(|_| bad(format!("line {}: bad index '{}'", k + 2, rec[0])))?;
            let inputs = rec[1..1 + columns.len()]
                .iter()
                .map(|t| serde_json::from_str(t).unwrap_or_else(|_| Value::String(t.clone())))
                .collect();
            let metrics = rec[1 + columns.len()..width - 1]
                .iter()
                .map(|t| t.parse::<f64>().map_err(|_| bad(format!("line {}: bad number '{t}'", k + 2))))
                .collect::<Result<Vec<f64>>>()?;
            let error = Some(rec[width - 1].clone()).filter(|e| !e.is_empty());
            Ok(Row { index, inputs, metrics, error })
        })
        .collect()
}

/// Writes `bytes` to `path` atomically: into a temporary file beside it, then renamed over
/// it, so a reader (or a later `--resume`) sees the old file or the new one, never a part.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let io = |source| SimError::Write { path: path.to_path_buf(), source };
    let mut f = std::fs::File::create(&tmp).map_err(io)?;
    f.write_all(bytes).and_then(|_| f.sync_all()).map_err(io)?;
    drop(f);
    std::fs::rename(&tmp, path).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_reads_back_bit_for_bit() {
        let cols = vec!["a.b".to_string(), "robot".into(), "odd,\"name\"".into()];
        let mut m = Metrics::default();
        m.max_abs_error_m.norm = 0.1 + 0.2;
        m.manipulability_min = 1e-300;
        m.min_clearance_m = Some(-0.0);
        m.max_abs_torque.overall = f64::INFINITY;
        m.steps = 7;
        let rows = vec![
            Row::of_metrics(3, vec![Value::from(1.5), serde_json::json!({"type": "lwa4"}), Value::from("full")], &m),
            Row::failed(4, vec![Value::from(2), Value::from("x,y"), Value::from("a\"b")], "line one\n two".into()),
        ];
        let text = csv(&cols, &rows);
        let back = parse(&text, &cols, "t").unwrap();
        assert_eq!(back.len(), 2);
        for (a, b) in rows.iter().zip(&back) {
            assert_eq!(a.index, b.index);
            assert_eq!(a.inputs, b.inputs);
            assert_eq!(a.error, b.error);
            assert!(a.metrics.iter().zip(&b.metrics).all(|(x, y)| x.to_bits() == y.to_bits()), "{a:?} {b:?}");
        }
        assert_eq!(back[1].error.as_deref(), Some("line one two"));
        assert!(back[0].metric("objective_mean").unwrap().is_nan());
        // A cut-off file and another sweep's file are errors, not silently short tables.
        assert!(parse(&text[..text.len() - 1], &cols, "t").unwrap_err().to_string().contains("line break"));
        assert!(parse(&text, &cols[..2], "t").unwrap_err().to_string().contains("header"));
    }

    #[test]
    fn an_atomic_write_leaves_no_temporary_file() {
        let dir = std::env::temp_dir().join(format!("lwa4_atomic_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("x.csv");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
