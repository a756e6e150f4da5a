//! Runs one kinematics or dynamics call `K` times on the LWA4 or the Panda, for counting
//! its instructions per call under callgrind (the count of `K = 2000` less that of
//! `K = 1000`, over 1000, leaves out start-up and model loading):
//!
//! `cargo build --profile bench -p lwa4-kin --example call_counts`, then
//! `valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/call_counts crba 1000 [URDF FRAME]`
//! (the total `Collected` line).
//!
//! Calls: `fk`, `crba`, `rnea`, `aba` (forward dynamics), at a fixed state.

use std::hint::black_box;

use lwa4_kin::{Robot, UrdfOptions, Workspace};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: call_counts fk|crba|rnea|aba K [URDF FRAME]";
    let (call, k) = match (args.get(1), args.get(2).and_then(|k| k.parse::<usize>().ok())) {
        (Some(c), Some(k)) => (c.as_str(), k),
        _ => {
            eprintln!("{usage}");
            std::process::exit(2);
        }
    };
    let robot = match (args.get(3), args.get(4)) {
        (Some(urdf), Some(frame)) => {
            Robot::from_urdf_file(urdf, &UrdfOptions { tip: Some(frame.clone()), ..Default::default() }).unwrap_or_else(
                |e| {
                    eprintln!("{urdf}: {e}");
                    std::process::exit(2)
                },
            )
        }
        _ => Robot::lwa4(),
    };
    let n = robot.dof();
    let mut ws = Workspace::new(&robot);
    let q: Vec<f64> = (0..n).map(|i| 0.3 + 0.17 * i as f64).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.2 - 0.05 * i as f64).collect();
    let v: Vec<f64> = (0..n).map(|i| 1.0 - 0.3 * i as f64).collect();
    for _ in 0..k {
        let ok = match call {
            "fk" => lwa4_kin::forward_kinematics(&robot, &mut ws, black_box(&q)).is_ok(),
            "crba" => lwa4_kin::crba(&robot, &mut ws, black_box(&q)).is_ok(),
            "rnea" => lwa4_kin::rnea(&robot, &mut ws, black_box(&q), black_box(&qd), black_box(&v)).is_ok(),
            "aba" => lwa4_kin::forward_dynamics(&robot, &mut ws, black_box(&q), black_box(&qd), black_box(&v)).is_ok(),
            _ => {
                eprintln!("{usage}");
                std::process::exit(2);
            }
        };
        assert!(ok, "{call} failed");
        black_box(&ws);
    }
}
