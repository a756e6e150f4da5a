//! `lwa4-fuzz`: a deterministic fuzzer for lwa4 on the stable toolchain (no cargo-fuzz,
//! no nightly). See docs/robustness.md.
//!
//! Three targets, each fed by a seeded generator and mutator (SplitMix64, so a run is
//! reproducible from its seed and case number):
//!
//! - `urdf`: the URDF files of `models/` mutated (bytes flipped, ranges cut, duplicated or
//!   moved, numbers replaced by extremes — `1e308`, `-0`, `NaN`, `inf`, `5e-324` —, tags
//!   nested a few hundred deep, text truncated) → `Robot::from_urdf_str`, and on success
//!   every kinematics/dynamics call at `q = 0`;
//! - `scenario`: the built-in scenarios as JSON and TOML (`lwa4 show`'s text) mutated as
//!   text and as data (a number replaced by an extreme, a key removed, a value's type
//!   changed) → `Scenario::from_json`/`from_toml` → a run of at most 0.1 s;
//! - `arrays`: random arrays (random lengths around n, entries drawn from ordinary values,
//!   huge and tiny magnitudes, NaN and ±inf) → every checked entry point of `lwa4-kin`
//!   (FK, Jacobians, their derivatives, RNEA, CRBA, ABA, energies, measures and their
//!   gradients) and the model setters, on the LWA4, its URDF, the Panda and random DH arms.
//!
//! A failure is a panic (caught with `catch_unwind`), a result handed back as `Ok` that is
//! not finite (the silent NaN of issue 10), a run whose metrics are not all finite, or a
//! case that exceeds its time budget: a watchdog thread then prints the case and ends the
//! process with exit code 3 (a hung call cannot be stopped from outside). Errors are fine:
//! they are `Result`s of the crates' typed error enums by construction.
//!
//! ```text
//! cargo run -p lwa4-fuzz -- [--seed S] [--urdf N] [--scenario N] [--arrays N] [--budget SECONDS]
//! ```
//!
//! Exit code 0 when every case passed, 1 when some failed (each printed with its seed and
//! case number), 3 on a hang.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use lwa4_kin::math::Vec3;
use lwa4_kin::{DhRow, Inertia, JointKind, Robot, UrdfOptions, Workspace};
use lwa4_sim::{Scenario, scenario::BUILTIN};

// ---------------------------------------------------------------------- generator

/// SplitMix64 (Steele, Lea, Flood 2014): a tiny, fast, well-mixed 64-bit generator.
#[derive(Clone)]
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `0..n` (n > 0).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[self.below(v.len())]
    }
}

/// The values a mutated number becomes: the edges of f64 and of the models.
const EXTREMES: [f64; 22] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    1e-300,
    5e-324,
    f64::MIN_POSITIVE,
    1e-13,
    1e6,
    -1e6,
    1e12,
    1e100,
    1e200,
    -1e200,
    1e300,
    1e308,
    -1e308,
    f64::MAX,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
];

/// One random number: mostly ordinary (|x| ≲ 3), sometimes a random magnitude
/// 10^(−320..308), sometimes one of [`EXTREMES`].
fn number(rng: &mut Rng) -> f64 {
    match rng.below(10) {
        0..=5 => (rng.unit() - 0.5) * 6.0,
        6 | 7 => {
            let e = rng.below(629) as i32 - 320;
            let s = if rng.chance(0.5) { -1.0 } else { 1.0 };
            s * (1.0 + rng.unit()) * 10f64.powi(e)
        }
        _ => *rng.pick(&EXTREMES),
    }
}

/// A vector of about `n` numbers (sometimes one more or fewer, sometimes empty).
fn array(rng: &mut Rng, n: usize) -> Vec<f64> {
    let len = match rng.below(20) {
        0 => 0,
        1 => n + 1,
        2 => n.saturating_sub(1),
        _ => n,
    };
    // Mostly one kind of value per array, so that a whole ordinary array occurs often.
    let ordinary = rng.chance(0.5);
    (0..len).map(|_| if ordinary && rng.chance(0.95) { (rng.unit() - 0.5) * 6.0 } else { number(rng) }).collect()
}

fn vec3(rng: &mut Rng) -> Vec3 {
    Vec3::new(number(rng), number(rng), number(rng))
}

// ---------------------------------------------------------------------- mutator

/// Byte offsets of every number-looking token of `text`.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let start = i;
        if b[i] == b'-' || b[i].is_ascii_digit() {
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E' | b'-' | b'+')) {
                i += 1;
            }
            if b[start..i].iter().any(u8::is_ascii_digit) {
                spans.push((start, i));
            }
        } else {
            i += 1;
        }
    }
    spans
}

/// A number as text, in one of the spellings parsers meet.
fn number_text(rng: &mut Rng) -> String {
    let x = number(rng);
    match rng.below(4) {
        0 => format!("{x:e}"),
        1 => format!("{x}"),
        2 => (*rng.pick(&["nan", "NaN", "inf", "-inf", "1e999", "-", "1e", ".", "0x10", "1_0"])).to_string(),
        _ => format!("{x:.3}"),
    }
}

/// One mutation of `text` (several are chained by [`mutate`]).
fn mutate_once(rng: &mut Rng, text: &mut Vec<u8>, snippets: &[&str]) {
    let len = text.len();
    match rng.below(9) {
        // Replace a number.
        0..=2 => {
            // Spans of the (lossily) valid text, so that they index the bytes replaced.
            let s = String::from_utf8_lossy(text).into_owned();
            *text = s.clone().into_bytes();
            let spans = number_spans(&s);
            if !spans.is_empty() {
                let (a, b) = *rng.pick(&spans);
                text.splice(a..b, number_text(rng).into_bytes());
            }
        }
        // Flip a byte.
        3 if len > 0 => {
            let i = rng.below(len);
            text[i] = (rng.next() & 0xFF) as u8;
        }
        // Delete a range.
        4 if len > 0 => {
            let a = rng.below(len);
            let b = (a + rng.below(200) + 1).min(len);
            text.drain(a..b);
        }
        // Duplicate a range somewhere else.
        5 if len > 0 => {
            let a = rng.below(len);
            let b = (a + rng.below(400) + 1).min(len);
            let piece: Vec<u8> = text[a..b].to_vec();
            let at = rng.below(len + 1);
            text.splice(at..at, piece);
        }
        // Insert a snippet of the format.
        6 => {
            let at = rng.below(len + 1);
            text.splice(at..at, rng.pick(snippets).as_bytes().iter().copied());
        }
        // Nest: one tag or bracket, mostly a few hundred levels, one time in eight up to the
        // 20 000 levels that overflowed the recursive XML parser's stack before the depth
        // guard (lwa4_kin's xml_guard) bounded them.
        7 => {
            let depth = 1 + if rng.below(8) == 0 { rng.below(20_000) } else { rng.below(400) };
            let (open, close) = *rng.pick(&[("<a>", "</a>"), ("[", "]"), ("{\"a\":", "}")]);
            let at = rng.below(len + 1);
            let mut piece = open.repeat(depth);
            piece.push_str(&close.repeat(depth));
            text.splice(at..at, piece.into_bytes());
        }
        // Truncate.
        _ => {
            let keep = rng.below(len + 1);
            text.truncate(keep);
        }
    }
}

/// `base` mutated 1..=4 times; lossily valid UTF-8 (the parsers take `&str`).
fn mutate(rng: &mut Rng, base: &str, snippets: &[&str]) -> String {
    let mut text = base.as_bytes().to_vec();
    for _ in 0..1 + rng.below(4) {
        mutate_once(rng, &mut text, snippets);
    }
    String::from_utf8_lossy(&text).into_owned()
}

const URDF_SNIPPETS: [&str; 10] = [
    "<link name=\"x\"/>",
    "<joint name=\"j\" type=\"revolute\"><parent link=\"base_link\"/><child link=\"x\"/><axis xyz=\"0 0 1\"/></joint>",
    "<joint name=\"k\" type=\"planar\"><parent link=\"x\"/><child link=\"x\"/></joint>",
    "<inertial><mass value=\"1e308\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"5\"/></inertial>",
    "<origin xyz=\"1e308 0 0\" rpy=\"nan 0 0\"/>",
    "<axis xyz=\"0 0 0\"/>",
    "<limit lower=\"1\" upper=\"-1\" effort=\"-1\" velocity=\"nan\"/>",
    "<!-- -->",
    "<![CDATA[<]]>",
    "&amp;&#0;&#xFFFFFF;",
];

const JSON_SNIPPETS: [&str; 8] =
    ["null", "{}", "[]", "\"\"", "1e400", "-0", "{\"type\": \"nope\"}", "\"max_step\": 1e-3,"];

const TOML_SNIPPETS: [&str; 6] = ["\n[sim]\n", "dt = 1e-300\n", "x = nan\n", "\"\"\"", "[[a]]\n", "= ="];

/// A numeric mutation of a scenario: one number of it replaced by [`number`], or (when
/// `perturb`) scaled by a factor in [0.5, 1.5] (so that most mutants still parse and run,
/// and the run path sees extreme and unusual parameters).
fn mutate_number(rng: &mut Rng, v: &mut serde_json::Value, perturb: bool) {
    use serde_json::Value;
    let mut leaves = Vec::new();
    fn collect<'a>(v: &'a mut Value, out: &mut Vec<&'a mut Value>) {
        match v {
            Value::Number(_) => out.push(v),
            Value::Object(m) => m.values_mut().for_each(|x| collect(x, out)),
            Value::Array(a) => a.iter_mut().for_each(|x| collect(x, out)),
            _ => {}
        }
    }
    collect(v, &mut leaves);
    if !leaves.is_empty() {
        let i = rng.below(leaves.len());
        let old = leaves[i].as_f64().unwrap_or(0.0);
        let x = if perturb { old * (0.5 + rng.unit()) } else { number(rng) };
        *leaves[i] = serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number);
    }
}

/// A data-level mutation of a scenario: a random leaf replaced (an extreme number, a
/// string, null, a list), or a key of an object removed.
fn mutate_value(rng: &mut Rng, v: &mut serde_json::Value) {
    use serde_json::Value;
    let descend = rng.chance(0.8);
    match v {
        Value::Object(m) if !m.is_empty() && descend => {
            let key = m.keys().nth(rng.below(m.len())).cloned().unwrap_or_default();
            if rng.chance(0.1) {
                m.remove(&key);
            } else if let Some(n) = m.get_mut(&key) {
                mutate_value(rng, n);
            }
            return;
        }
        Value::Array(a) if !a.is_empty() && descend => {
            let i = rng.below(a.len());
            mutate_value(rng, &mut a[i]);
            return;
        }
        _ => {}
    }
    *v = match rng.below(6) {
        0..=2 => {
            let x = number(rng);
            serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
        }
        3 => Value::String((*rng.pick(&["", "rk4", "bs23", "zoh", "nope", "full"])).into()),
        4 => Value::Array(vec![Value::from(number(rng).clamp(-1e300, 1e300)); rng.below(9)]),
        _ => Value::Null,
    };
}

// ---------------------------------------------------------------------- checks

/// What one case found wrong, if anything.
type Verdict = Result<(), String>;

fn finite(what: &str, v: &[f64]) -> Verdict {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(format!("{what} returned Ok with a non-finite entry [{i}] = {}", v[i])),
        None => Ok(()),
    }
}

/// Calls every checked entry point of `lwa4-kin` on `robot` with the arrays drawn by
/// `rng`, and checks that each `Ok` result is finite.
fn kin_calls(robot: &Robot, ws: &mut Workspace, rng: &mut Rng) -> Verdict {
    let n = robot.dof();
    let (q, qd, qdd) = (array(rng, n), array(rng, n), array(rng, n));
    let p = vec3(rng);
    let u = vec3(rng);
    let link = rng.below(n + 2);
    macro_rules! check {
        ($name:literal, $call:expr, |$r:ident| $slice:expr) => {
            if let Ok($r) = $call {
                finite($name, $slice)?;
            }
        };
    }
    check!("tool_position", lwa4_kin::tool_position(robot, ws, &q), |r| r.as_slice());
    if let Ok(poses) = lwa4_kin::link_poses(robot, ws, &q) {
        for pose in poses {
            finite("link_poses", pose.translation.vector.as_slice())?;
            finite("link_poses", pose.rotation.coords.as_slice())?;
        }
    }
    check!("tool_jacobian", lwa4_kin::tool_jacobian(robot, ws, &q), |r| r.as_slice());
    check!("point_jacobian", lwa4_kin::point_jacobian(robot, ws, &q, link, &p), |r| r.as_slice());
    check!("tool_jacobian_dot", lwa4_kin::tool_jacobian_dot(robot, ws, &q, &qd), |r| r.as_slice());
    check!("point_jacobian_dot", lwa4_kin::point_jacobian_dot(robot, ws, &q, &qd, link, &p), |r| r.as_slice());
    check!("tool_jdot_qd", lwa4_kin::tool_jdot_qd(robot, ws, &q, &qd), |r| r.as_slice());
    check!("rnea", lwa4_kin::rnea(robot, ws, &q, &qd, &qdd), |r| r.as_slice());
    check!("bias", lwa4_kin::bias(robot, ws, &q, &qd), |r| r.as_slice());
    check!("coriolis", lwa4_kin::coriolis(robot, ws, &q, &qd), |r| r.as_slice());
    check!("gravity", lwa4_kin::gravity(robot, ws, &q), |r| r.as_slice());
    check!("gravity_dot", lwa4_kin::gravity_dot(robot, ws, &q, &qd), |r| r.as_slice());
    check!("crba", lwa4_kin::crba(robot, ws, &q), |r| r.as_slice());
    check!("forward_dynamics", lwa4_kin::forward_dynamics(robot, ws, &q, &qd, &qdd), |r| r.as_slice());
    check!("forward_dynamics_crba", lwa4_kin::forward_dynamics_crba(robot, ws, &q, &qd, &qdd), |r| r.as_slice());
    check!("kinetic_energy", lwa4_kin::kinetic_energy(robot, ws, &q, &qd), |r| &[r]);
    check!("potential_energy", lwa4_kin::potential_energy(robot, ws, &q), |r| &[r]);
    check!("det_jjt", lwa4_kin::det_jjt(robot, ws, &q), |r| &[r]);
    check!("manipulability", lwa4_kin::manipulability(robot, ws, &q), |r| &[r]);
    check!("det_jjt_gradient", lwa4_kin::det_jjt_gradient(robot, ws, &q), |r| r.as_slice());
    check!("det_jjt_gradient_dot", lwa4_kin::det_jjt_gradient_dot(robot, ws, &q, &qd), |r| r.as_slice());
    check!("manipulability_gradient", lwa4_kin::manipulability_gradient(robot, ws, &q), |r| r.as_slice());
    check!("manipulability_gradient_dot", lwa4_kin::manipulability_gradient_dot(robot, ws, &q, &qd), |r| r.as_slice());
    check!("compatibility", lwa4_kin::compatibility(robot, ws, &q, &u), |r| &[r]);
    check!("compatibility_gradient", lwa4_kin::compatibility_gradient(robot, ws, &q, &u), |r| r.as_slice());
    check!("compatibility_gradient_dot", lwa4_kin::compatibility_gradient_dot(robot, ws, &q, &qd, &u), |r| r
        .as_slice());
    Ok(())
}

/// The model setters with random values; a robot they accept must still give finite
/// results at ordinary inputs (q = qd = 0).
fn model_calls(robot: &Robot, rng: &mut Rng) -> Verdict {
    let mut r = robot.clone();
    match rng.below(5) {
        0 => {
            let _ = r.set_gravity(vec3(rng));
        }
        1 => {
            let _ = r.set_tool_offset(vec3(rng));
        }
        2 => {
            if let Ok(s) = r.with_scaled_masses(number(rng)) {
                r = s;
            }
        }
        3 => {
            let k = 1 + rng.below(r.dof() + 1);
            let i = Inertia::solid_cylinder(number(rng), number(rng), vec3(rng), vec3(rng));
            let _ = r.set_inertia(k, i);
        }
        _ => {
            let rows: Vec<DhRow> = (0..1 + rng.below(8))
                .map(|_| DhRow {
                    kind: if rng.chance(0.3) { JointKind::Prismatic } else { JointKind::Revolute },
                    d: number(rng),
                    a: number(rng),
                    alpha: number(rng),
                    theta: number(rng),
                })
                .collect();
            match Robot::from_dh(&rows, vec3(rng)) {
                Ok(d) => r = d,
                Err(_) => return Ok(()),
            }
        }
    }
    at_rest(&r)
}

/// Every call at q = q̇ = 0 (the least a model that loaded must survive) gives finite
/// results or an error.
fn at_rest(robot: &Robot) -> Verdict {
    let mut ws = Workspace::new(robot);
    let z = vec![0.0; robot.dof()];
    let mut rng = Rng::new(0);
    kin_calls(robot, &mut ws, &mut rng)?;
    if let Ok(g) = lwa4_kin::gravity(robot, &mut ws, &z) {
        finite("gravity at rest", g.as_slice())?;
    }
    Ok(())
}

// ---------------------------------------------------------------------- targets

fn urdf_case(corpus: &[String], rng: &mut Rng) -> Verdict {
    let base = &corpus[rng.below(corpus.len())];
    let text = mutate(rng, base, &URDF_SNIPPETS);
    let opts = UrdfOptions::default();
    match Robot::from_urdf_str(&text, &opts) {
        Ok(robot) => at_rest(&robot),
        Err(_) => Ok(()),
    }
}

fn scenario_case(corpus: &[(String, bool)], rng: &mut Rng) -> Verdict {
    let (base, toml) = corpus[rng.below(corpus.len())].clone();
    let parsed = if rng.chance(0.7) {
        // Data-level: parse, mutate a value, parse that.
        let mut v: serde_json::Value = if toml {
            match Scenario::from_toml(&base).and_then(|s| s.to_json()) {
                Ok(j) => serde_json::from_str(&j).map_err(|e| e.to_string())?,
                Err(e) => return Err(format!("a built-in scenario does not round-trip through TOML: {e}")),
            }
        } else {
            serde_json::from_str(&base).map_err(|e| e.to_string())?
        };
        for _ in 0..1 + rng.below(3) {
            let r = rng.unit();
            if r < 0.7 {
                mutate_number(rng, &mut v, r < 0.4);
            } else {
                mutate_value(rng, &mut v);
            }
        }
        Scenario::from_value(v)
    } else if toml {
        Scenario::from_toml(&mutate(rng, &base, &TOML_SNIPPETS))
    } else {
        Scenario::from_json(&mutate(rng, &base, &JSON_SNIPPETS))
    };
    let Ok(mut s) = parsed else { return Ok(()) };
    // A run of at most 0.1 s with at most ~100 steps (the budget of a case). The step and
    // durations the mutator chose are kept when they are already within that.
    if s.sim.duration.is_nan() || s.sim.duration > 0.1 {
        s.sim.duration = 0.1;
    }
    if s.sim.dt.is_nan() || s.sim.dt < 1e-3 {
        s.sim.set_dt(1e-3);
    }
    // A URDF path the mutator made up cannot be read here; the built-in arm instead.
    s.robot = Default::default();
    match lwa4_sim::run(&s) {
        Ok(run) => {
            let m = &run.metrics;
            let optional = [m.objective_mean, m.min_clearance_m, m.min_clearance_time_s];
            if optional.iter().flatten().any(|x| !x.is_finite()) {
                return Err(format!("a run returned Ok with a NaN optional metric: {optional:?}"));
            }
            let json = serde_json::to_value(m).map_err(|e| e.to_string())?;
            if let Some(path) = null_in(&json, String::new()) {
                return Err(format!("a run returned Ok with a null (NaN) metric {path}"));
            }
            finite("the series", &run.series.q.data)?;
            OK_RUNS.fetch_add(1, Ordering::Relaxed);
            Ok(())
        }
        Err(_) => Ok(()),
    }
}

/// Metrics that are `None` (serialised as `null`) when there is nothing to report.
const OPTIONAL_METRICS: [&str; 5] =
    ["objective_mean", "min_clearance_m", "min_clearance_time_s", "first_time_s", "stage_times_s"];

/// Runs that ended `Ok` (the rest were rejected with an error, as most mutants are).
static OK_RUNS: AtomicU64 = AtomicU64::new(0);

/// The path of the first `null` in `v` (a NaN metric serialises as `null`) other than
/// the [`OPTIONAL_METRICS`].
fn null_in(v: &serde_json::Value, at: String) -> Option<String> {
    match v {
        serde_json::Value::Null if OPTIONAL_METRICS.iter().any(|k| at.ends_with(&format!(".{k}"))) => None,
        serde_json::Value::Null => Some(at),
        serde_json::Value::Object(m) => m.iter().find_map(|(k, x)| null_in(x, format!("{at}.{k}"))),
        serde_json::Value::Array(a) => a.iter().enumerate().find_map(|(i, x)| null_in(x, format!("{at}[{i}]"))),
        _ => None,
    }
}

// ---------------------------------------------------------------------- driver

struct Args {
    seed: u64,
    urdf: u64,
    scenario: u64,
    arrays: u64,
    budget: f64,
}

fn args() -> Result<Args, String> {
    let mut a = Args { seed: 1, urdf: 20_000, scenario: 300, arrays: 100_000, budget: 20.0 };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let value = it.next().ok_or(format!("{flag} needs a value"))?;
        let num = || value.parse::<u64>().map_err(|e| format!("{flag} {value}: {e}"));
        match flag.as_str() {
            "--seed" => a.seed = num()?,
            "--urdf" => a.urdf = num()?,
            "--scenario" => a.scenario = num()?,
            "--arrays" => a.arrays = num()?,
            "--budget" => a.budget = value.parse().map_err(|e| format!("--budget {value}: {e}"))?,
            _ => return Err(format!("unknown flag {flag} (--seed, --urdf, --scenario, --arrays, --budget)")),
        }
    }
    Ok(a)
}

/// The case running now, for the watchdog: its start (µs since the fuzzer started, 0
/// when idle) and a description.
struct Current {
    started_us: AtomicU64,
    what: Mutex<String>,
}

fn main() {
    let args = match args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models");
    let urdfs: Vec<String> = ["lwa4.urdf", "lwa4d/lwa4d.urdf", "lwa4d/lwa4d_podest.urdf", "panda/panda.urdf"]
        .iter()
        .map(|f| std::fs::read_to_string(format!("{models}/{f}")).unwrap_or_else(|e| panic!("{models}/{f}: {e}")))
        .collect();
    let mut scenarios = Vec::new();
    for name in BUILTIN {
        let s = Scenario::builtin(name).expect("built-in scenario");
        scenarios.push((s.to_json().expect("to JSON"), false));
        scenarios.push((s.to_toml().expect("to TOML"), true));
    }
    let robots: Vec<Robot> = vec![
        Robot::lwa4(),
        Robot::from_urdf_str(&urdfs[0], &UrdfOptions::default()).expect("models/lwa4.urdf"),
        Robot::from_urdf_str(&urdfs[3], &UrdfOptions { tip: Some("panda_link8".into()), ..Default::default() })
            .or_else(|_| Robot::from_urdf_str(&urdfs[3], &UrdfOptions::default()))
            .expect("models/panda/panda.urdf"),
    ];
    let mut workspaces: Vec<Workspace> = robots.iter().map(Workspace::new).collect();

    // Panics are counted, not printed as they happen: the hook keeps the last message.
    let last_panic = Arc::new(Mutex::new(String::new()));
    {
        let last = Arc::clone(&last_panic);
        std::panic::set_hook(Box::new(move |info| {
            if let Ok(mut l) = last.lock() {
                *l = info.to_string();
            }
        }));
    }
    let t0 = Instant::now();
    let current = Arc::new(Current { started_us: AtomicU64::new(0), what: Mutex::new(String::new()) });
    {
        let current = Arc::clone(&current);
        let budget_us = (args.budget * 1e6) as u64;
        std::thread::spawn(move || {
            loop {
                std::thread::sleep(Duration::from_millis(100));
                let s = current.started_us.load(Ordering::Acquire);
                let now = t0.elapsed().as_micros() as u64;
                if s != 0 && now.saturating_sub(s) > budget_us {
                    let what = current.what.lock().map(|w| w.clone()).unwrap_or_default();
                    eprintln!("HANG: {what} ran longer than {} s; stopping", args.budget);
                    std::process::exit(3);
                }
            }
        });
    }

    let mut failures = 0u64;
    let mut report = Vec::new();
    let targets: [(&str, u64); 3] = [("urdf", args.urdf), ("scenario", args.scenario), ("arrays", args.arrays)];
    for (t, (target, count)) in targets.iter().enumerate() {
        let started = Instant::now();
        let (mut panics, mut wrong) = (0u64, 0u64);
        for case in 0..*count {
            // Each case from its own stream: (seed, target, case) → a reproducible input.
            let mut rng = Rng::new(args.seed ^ ((t as u64 + 1) << 56) ^ case.wrapping_mul(0x2545_F491_4F6C_DD1D));
            rng.next();
            if let Ok(mut w) = current.what.lock() {
                *w = format!("{target} case {case} (seed {})", args.seed);
            }
            current.started_us.store(t0.elapsed().as_micros() as u64 + 1, Ordering::Release);
            let verdict = catch_unwind(AssertUnwindSafe(|| match *target {
                "urdf" => urdf_case(&urdfs, &mut rng),
                "scenario" => scenario_case(&scenarios, &mut rng),
                _ => {
                    let k = rng.below(robots.len() + 1);
                    if k == robots.len() {
                        model_calls(&robots[rng.below(robots.len())], &mut rng)
                    } else {
                        kin_calls(&robots[k], &mut workspaces[k], &mut rng)
                    }
                }
            }));
            current.started_us.store(0, Ordering::Release);
            let problem = match verdict {
                Ok(Ok(())) => None,
                Ok(Err(e)) => {
                    wrong += 1;
                    Some(e)
                }
                Err(_) => {
                    panics += 1;
                    Some(format!("panic: {}", last_panic.lock().map(|l| l.clone()).unwrap_or_default()))
                }
            };
            if let Some(p) = problem {
                failures += 1;
                if failures <= 20 {
                    eprintln!("FAIL {target} case {case} (seed {}): {p}", args.seed);
                }
                // A panic may leave a workspace half written: start it afresh.
                workspaces = robots.iter().map(Workspace::new).collect();
            }
        }
        let secs = started.elapsed().as_secs_f64();
        report.push(format!(
            "{target:>8}: {count:>8} inputs, {panics} panics, {wrong} non-finite/wrong results, {secs:.1} s ({:.0} inputs/s)",
            *count as f64 / secs.max(1e-9)
        ));
    }
    for line in &report {
        println!("{line}");
    }
    println!("scenario runs that ended Ok: {}", OK_RUNS.load(Ordering::Relaxed));
    let total: u64 = targets.iter().map(|t| t.1).sum();
    println!(
        "lwa4-fuzz: seed {}, {total} inputs, {failures} failures, 0 hangs (budget {} s per case), {:.1} s",
        args.seed,
        args.budget,
        t0.elapsed().as_secs_f64()
    );
    std::process::exit(if failures == 0 { 0 } else { 1 });
}
