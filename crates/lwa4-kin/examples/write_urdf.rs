//! Writes `models/lwa4.urdf`: the built-in arm, `Robot::lwa4().to_urdf()`.
//!
//! ```text
//! cargo run -p lwa4-kin --example write_urdf            # writes <repo>/models/lwa4.urdf
//! cargo run -p lwa4-kin --example write_urdf -- out.urdf
//! ```
//!
//! The test `tests/urdf.rs::committed_model_is_the_generated_one` fails when the committed
//! file differs from this output.

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = match std::env::args_os().nth(1) {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/lwa4.urdf"),
    };
    let text = lwa4_kin::Robot::lwa4().to_urdf();
    std::fs::write(&path, text)?;
    println!("wrote {}", path.display());
    Ok(())
}
