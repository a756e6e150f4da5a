//! Simulation (placeholder until issue 4 lands).
