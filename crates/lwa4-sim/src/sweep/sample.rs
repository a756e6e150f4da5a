//! Random values that depend on `(seed, sample, axis)` only: a counter-based generator.
//!
//! Every draw starts a fresh SplitMix64 stream (Steele, Lea & Flood, *Fast splittable
//! pseudorandom number generators*, OOPSLA 2014) from a key mixed from the sweep's seed,
//! the sample number and a hash of the axis's column name (its `name`, or else its path:
//! two sweeps that name an axis alike draw alike, whatever field it sets). So a run's values are a function of
//! the sweep and its index alone: not of the order runs are executed in, the number of
//! workers, the machine they run on (for the same `libm`: `ln`, `exp`, `cos` are the
//! platform's), or the other axes. Keyed by the sample number rather than the run index,
//! sample `s` of every grid point draws the same values (common random numbers: methods
//! on a grid axis are compared on the same random obstacle placements).

use serde_json::Value;

use super::spec::Distribution;

/// SplitMix64's output function (the finaliser of MurmurHash3's 64-bit variant with
/// Stafford's "Mix13" constants).
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// SplitMix64's increment (the odd integer nearest 2⁶⁴/φ).
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The 64-bit FNV-1a hash (Fowler, Noll, Vo) of `bytes`: stable across platforms and
/// releases (the Python module's pickles checksum their data with it too).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xCBF2_9CE4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01B3))
}

/// The stable hash of an axis's column name: its [`fnv1a`].
pub fn path_hash(path: &str) -> u64 {
    fnv1a(path.as_bytes())
}

/// A SplitMix64 stream.
#[derive(Debug, Clone)]
pub struct Stream {
    state: u64,
}

impl Stream {
    /// The stream of draw `sample` of the axis with path hash `axis` under `seed`.
    pub fn new(seed: u64, sample: u64, axis: u64) -> Stream {
        let key = mix(mix(seed.wrapping_add(GAMMA)) ^ sample.wrapping_mul(GAMMA)) ^ mix(axis);
        Stream { state: mix(key) }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GAMMA);
        mix(self.state)
    }

    /// Uniform on `[0, 1)`, 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform on `0..n` (`n > 0`), by the multiply-high method (Lemire 2019; the bias is
    /// below 2⁻⁶⁴·n).
    pub fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

impl Distribution {
    /// Checks the parameters; the reason is one line.
    pub fn check(&self) -> Result<(), String> {
        let finite =
            |name: &str, v: f64| if v.is_finite() { Ok(()) } else { Err(format!("{name} must be finite, got {v}")) };
        match *self {
            Distribution::Uniform { low, high } => {
                finite("low", low)?;
                finite("high", high)?;
                if high <= low {
                    return Err(format!("uniform: high ({high}) must be greater than low ({low})"));
                }
            }
            Distribution::LogUniform { low, high } => {
                finite("low", low)?;
                finite("high", high)?;
                if low <= 0.0 || high <= low {
                    return Err(format!("log_uniform: needs 0 < low < high, got low {low}, high {high}"));
                }
            }
            Distribution::Normal { mean, std } => {
                finite("mean", mean)?;
                finite("std", std)?;
                if std < 0.0 {
                    return Err(format!("normal: std must be at least 0, got {std}"));
                }
            }
            Distribution::Choice { ref values } => {
                if values.is_empty() {
                    return Err("choice: needs at least one value".into());
                }
            }
        }
        Ok(())
    }

    /// Draws one value from `stream` (a checked distribution).
    pub fn draw(&self, stream: &mut Stream) -> Value {
        let number = |x: f64| serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number);
        match self {
            Distribution::Uniform { low, high } => number(low + (high - low) * stream.next_f64()),
            Distribution::LogUniform { low, high } => {
                let (a, b) = (low.ln(), high.ln());
                number((a + (b - a) * stream.next_f64()).exp().clamp(*low, *high))
            }
            Distribution::Normal { mean, std } => {
                // Box–Muller (1958): u1 in (0, 1] so that ln u1 is finite.
                let u1 = 1.0 - stream.next_f64();
                let u2 = stream.next_f64();
                number(mean + std * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos())
            }
            Distribution::Choice { values } => values[stream.below(values.len())].clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stream_depends_on_its_key_only() {
        let draw = |seed, s, a| Stream::new(seed, s, a).next_u64();
        assert_eq!(draw(1, 2, 3), draw(1, 2, 3));
        let all = [draw(1, 2, 3), draw(0, 2, 3), draw(1, 0, 3), draw(1, 2, 0), draw(2, 1, 3), draw(1, 3, 2)];
        for i in 0..all.len() {
            for j in 0..i {
                assert_ne!(all[i], all[j], "{i} {j}");
            }
        }
        assert_ne!(path_hash("a.b"), path_hash("b.a"));
    }

    /// The distributions' moments from 20 000 independent streams, against their exact
    /// values (5 standard errors).
    #[test]
    fn distributions_have_their_moments() {
        let n = 20_000;
        let stats = |d: &Distribution| {
            let xs: Vec<f64> = (0..n).map(|s| d.draw(&mut Stream::new(9, s, 1)).as_f64().unwrap()).collect();
            let mean = xs.iter().sum::<f64>() / n as f64;
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            (mean, var, xs)
        };
        let se = |var: f64| 5.0 * (var / n as f64).sqrt();
        let (m, v, xs) = stats(&Distribution::Uniform { low: 2.0, high: 5.0 });
        assert!((m - 3.5).abs() < se(0.75), "{m}");
        assert!((v - 0.75).abs() < 0.03, "{v}");
        assert!(xs.iter().all(|x| (2.0..5.0).contains(x)));
        let (m, v, _) = stats(&Distribution::Normal { mean: -1.0, std: 2.0 });
        assert!((m + 1.0).abs() < se(4.0), "{m}");
        assert!((v - 4.0).abs() < 0.15, "{v}");
        // ln of a log-uniform on [1, e²] is uniform on [0, 2): mean 1, variance 1/3.
        let (_, _, xs) = stats(&Distribution::LogUniform { low: 1.0, high: 2f64.exp() });
        let ln: Vec<f64> = xs.iter().map(|x| x.ln()).collect();
        let m = ln.iter().sum::<f64>() / n as f64;
        assert!((m - 1.0).abs() < se(1.0 / 3.0), "{m}");
        let d = Distribution::Choice { values: vec![Value::from("a"), Value::from("b"), Value::from("c")] };
        let mut counts = [0usize; 3];
        for s in 0..n {
            let v = d.draw(&mut Stream::new(3, s, 4));
            counts[["a", "b", "c"].iter().position(|x| v == *x).unwrap()] += 1;
        }
        for c in counts {
            let p = c as f64 / n as f64;
            assert!((p - 1.0 / 3.0).abs() < 5.0 * (2.0 / 9.0 / n as f64).sqrt(), "{counts:?}");
        }
    }

    #[test]
    fn bad_parameters_are_named() {
        for (d, expect) in [
            (Distribution::Uniform { low: 1.0, high: 1.0 }, "greater than low"),
            (Distribution::LogUniform { low: 0.0, high: 1.0 }, "0 < low < high"),
            (Distribution::Normal { mean: 0.0, std: -1.0 }, "std"),
            (Distribution::Normal { mean: f64::NAN, std: 1.0 }, "mean must be finite"),
            (Distribution::Choice { values: vec![] }, "at least one"),
        ] {
            let e = d.check().unwrap_err();
            assert!(e.contains(expect), "{e}");
        }
    }
}
