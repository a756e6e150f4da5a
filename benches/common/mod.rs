//! Shared by the benches: the fixed state generator, the choice of clock, a mid-trajectory
//! state of the thesis's loop.
//!
//! By default criterion measures wall-clock time. On a machine shared with other jobs (the
//! 2-core build machine, where other builds run beside the benches) wall time also counts
//! the time the benchmark thread waits for a core. `LWA4_BENCH_CLOCK=thread` measures the
//! benchmark thread's CPU time instead (`CLOCK_THREAD_CPUTIME_ID`, Linux), which is what the
//! code costs, whatever the neighbours do. On a quiet machine the two agree.

#![allow(dead_code)]

use criterion::Criterion;
use criterion::Throughput;
use criterion::measurement::{Measurement, ValueFormatter, WallTime};

/// SplitMix64: a fixed, dependency-free state generator.
pub struct SplitMix(pub u64);

impl SplitMix {
    /// Uniform in [0, 1).
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A vector of `n` values in `[-scale, scale]`.
    pub fn vec(&mut self, n: usize, scale: f64) -> Vec<f64> {
        (0..n).map(|_| scale * (2.0 * self.next() - 1.0)).collect()
    }
}

/// The Franka Emika Panda of `models/panda/panda.urdf`, tip `panda_hand_tcp` (the loader
/// leaves the fingers' subtree out; `benches/models/panda_arm.urdf` is the same chain for
/// Pinocchio's side of the comparison).
pub fn panda() -> lwa4_kin::Robot {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/panda/panda.urdf");
    let options = lwa4_kin::UrdfOptions { tip: Some("panda_hand_tcp".into()), ..Default::default() };
    lwa4_kin::Robot::from_urdf_file(path, &options).expect("the shipped Panda loads")
}

/// Wall-clock time since the first call, ns.
pub fn wall_ns() -> f64 {
    static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    START.get_or_init(std::time::Instant::now).elapsed().as_nanos() as f64
}

/// CPU time of the calling thread, ns.
#[cfg(target_os = "linux")]
pub fn thread_cpu_ns() -> f64 {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut ts = Timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is Linux's.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    ts.tv_sec as f64 * 1e9 + ts.tv_nsec as f64
}

/// Elsewhere: wall time (no portable thread clock in std).
#[cfg(not(target_os = "linux"))]
pub fn thread_cpu_ns() -> f64 {
    wall_ns()
}

/// Criterion measurement: CPU time of the benchmark thread (Linux; wall time elsewhere).
pub struct ThreadTime;

struct NsFormatter;

impl ValueFormatter for NsFormatter {
    fn scale_values(&self, ns: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if ns < 1e3 {
            (1.0, "ns")
        } else if ns < 1e6 {
            (1e-3, "µs")
        } else {
            (1e-6, "ms")
        };
        for v in values {
            *v *= factor;
        }
        unit
    }

    fn scale_throughputs(&self, _typical: f64, throughput: &Throughput, values: &mut [f64]) -> &'static str {
        let n = match *throughput {
            Throughput::Elements(n) | Throughput::Bytes(n) | Throughput::BytesDecimal(n) | Throughput::Bits(n) => n,
            Throughput::ElementsAndBytes { elements, .. } => elements,
        } as f64;
        for v in values {
            *v = n * 1e9 / *v;
        }
        "elem/s"
    }

    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for ThreadTime {
    type Intermediate = f64;
    type Value = f64;

    fn start(&self) -> f64 {
        thread_cpu_ns()
    }
    fn end(&self, start: f64) -> f64 {
        thread_cpu_ns() - start
    }
    fn add(&self, a: &f64, b: &f64) -> f64 {
        a + b
    }
    fn zero(&self) -> f64 {
        0.0
    }
    fn to_f64(&self, v: &f64) -> f64 {
        *v
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NsFormatter
    }
}

/// Runs the benches with the clock `LWA4_BENCH_CLOCK` asks for (`wall`, the default, or
/// `thread`), then prints criterion's summary.
pub fn run(wall: fn(&mut Criterion<WallTime>), thread: fn(&mut Criterion<ThreadTime>)) {
    let clock = std::env::var("LWA4_BENCH_CLOCK").unwrap_or_default();
    if clock == "thread" {
        println!("clock: CPU time of the benchmark thread (LWA4_BENCH_CLOCK=thread)");
        let mut c = Criterion::default().with_measurement(ThreadTime).configure_from_args();
        thread(&mut c);
        c.final_summary();
    } else {
        let mut c = Criterion::default().configure_from_args();
        wall(&mut c);
        c.final_summary();
    }
}

/// Runs the thesis's closed loop with singularity avoidance (semi-implicit Euler, 1 ms,
/// plant = model) to `t_end` and returns the state there (control.rs, stack.rs).
pub fn mid_trajectory_state(
    robot: &lwa4_kin::Robot,
    traj: &std::sync::Arc<lwa4_ctrl::ReferenceTrajectory>,
    t_end: f64,
) -> (Vec<f64>, Vec<f64>) {
    let obj: Box<dyn lwa4_ctrl::Objective> = Box::new(lwa4_ctrl::Singularity::new(50.0).unwrap());
    let mut c =
        lwa4_ctrl::Controller::new(robot, traj.clone(), Some(obj), lwa4_ctrl::ControllerConfig::thesis(7)).unwrap();
    let mut ws = lwa4_kin::Workspace::new(robot);
    let (mut q, mut qd) = (lwa4_kin::LWA4_Q0.to_vec(), vec![0.0; 7]);
    let dt = 1e-3;
    let steps = (t_end / dt).round() as usize;
    for k in 0..steps {
        let tau = c.step(k as f64 * dt, &q, &qd).unwrap().tau.clone();
        let qdd = lwa4_kin::forward_dynamics(robot, &mut ws, &q, &qd, tau.as_slice()).unwrap();
        for i in 0..7 {
            qd[i] += dt * qdd[i];
            q[i] += dt * qd[i];
        }
    }
    (q, qd)
}
