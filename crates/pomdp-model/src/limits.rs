//! Bounds on what reading one model may allocate, so that a small hostile
//! file (`states: 100000000` in 150 bytes, `T: * uniform` on 10⁵ states, a
//! damaged length in a saved model) is refused with a message saying what it
//! would need, before anything large is allocated.
//!
//! The readers estimate, from the declared sizes and from every statement
//! as it is read, the memory the finished model would take (see
//! [`declared_bytes`] and [`NONZERO_BYTES`]), and refuse as soon as the
//! estimate passes [`ReadLimits::max_bytes`]. Saved models are bounded
//! further by their own length: the bincode decoder may claim at most eight
//! bytes of memory per byte of payload.

use crate::ModelError;

/// The default cap on the memory reading one model may take: 4 GiB.
///
/// The largest shared benchmarks (RockSample\[7,8\], 12,545 states; the
/// people-finding problem, 20,230 states) need well under 1 GiB.
pub const DEFAULT_MAX_BYTES: u64 = 4 << 30;

/// Bytes one stored non-zero of T costs (a `u32` column and an `f64`).
pub const NONZERO_BYTES: u64 = 12;

/// Bytes one stored non-zero of O costs: the CSR matrix and its transpose
/// ([`crate::Pomdp::observation_by_z`]).
pub const OBSERVATION_NONZERO_BYTES: u64 = 2 * NONZERO_BYTES;

/// Caps on what reading one model may allocate.
///
/// ```
/// use pomdp_model::ReadLimits;
/// let limits = ReadLimits::from_gib(0.5)?;
/// assert_eq!(limits.max_bytes(), 1 << 29);
/// assert!(ReadLimits::from_gib(f64::NAN).is_err());
/// # Ok::<(), pomdp_model::ModelError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadLimits {
    max_bytes: u64,
    max_reward_terms: u64,
}

/// The default cap on the terms T(s'|s,a)·O(o|s',a)·r of the reduction of
/// `R:` statements to R(s,a) (eq. 31-32): 2.5·10⁸, a few seconds. The
/// shared benchmarks need at most a few million.
pub const DEFAULT_MAX_REWARD_TERMS: u64 = 250_000_000;

impl Default for ReadLimits {
    fn default() -> Self {
        Self {
            max_bytes: DEFAULT_MAX_BYTES,
            max_reward_terms: DEFAULT_MAX_REWARD_TERMS,
        }
    }
}

impl ReadLimits {
    /// At most `max_bytes` bytes for one model (any value is valid; 0
    /// refuses everything), and the default reward-term cap.
    pub fn with_max_bytes(max_bytes: u64) -> Self {
        Self {
            max_bytes,
            ..Self::default()
        }
    }

    /// The same limits with at most `terms` terms in the reduction of the
    /// `R:` statements (the reader's time, where the byte cap bounds its memory).
    pub fn reward_terms(self, terms: u64) -> Self {
        Self {
            max_reward_terms: terms,
            ..self
        }
    }

    /// The cap on the reward terms.
    pub fn max_reward_terms(&self) -> u64 {
        self.max_reward_terms
    }

    /// At most `gib` GiB for one model, as given to `--max-memory-gb`: a
    /// finite number above zero, else [`ModelError::InvalidParameter`].
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] (`max_memory_gb`) unless `gib` is finite and above
    /// zero.
    pub fn from_gib(gib: f64) -> Result<Self, ModelError> {
        if !(gib.is_finite() && gib > 0.0) {
            return Err(ModelError::InvalidParameter {
                name: "max_memory_gb",
                reason: format!("{gib} is not a finite number of GiB above zero"),
            });
        }
        // Saturates for absurdly large values, which is what a cap should do.
        Ok(Self::with_max_bytes((gib * (1u64 << 30) as f64) as u64))
    }

    /// The cap in bytes.
    pub fn max_bytes(&self) -> u64 {
        self.max_bytes
    }

    /// `Err(message)` when `needed` bytes pass the cap; the message says
    /// what needs them, how much, and how to raise the cap.
    pub(crate) fn check(&self, needed: u128, what: impl FnOnce() -> String) -> Result<(), String> {
        if needed <= u128::from(self.max_bytes) {
            return Ok(());
        }
        Err(format!(
            "{} would need about {} of memory, above the reader's limit of {} \
             (the caller can raise it: pomdp_model::ReadLimits)",
            what(),
            human_bytes(needed),
            human_bytes(u128::from(self.max_bytes))
        ))
    }
}

/// The memory a model with these sizes needs before its first non-zero:
/// per state-action pair the reward R(s,a) and the reset flag; per state the
/// start belief (twice while a reader fills it); per action the CSR row
/// pointers of T, O and the transposed O.
pub fn declared_bytes(states: usize, actions: usize, observations: usize) -> u128 {
    let (ns, na, nz) = (states as u128, actions as u128, observations as u128);
    ns * na * (8 + 1) + ns * (2 * 8 + 12) + na * (2 * (ns + 1) + nz + 1) * 8
}

/// `1.5 GiB`, `12.0 MiB`, `300 B`.
pub(crate) fn human_bytes(bytes: u128) -> String {
    const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    if bytes < 1024 {
        return format!("{bytes} B");
    }
    let mut value = bytes as f64 / 1024.0;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    format!("{value:.1} {}", UNITS[unit])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caps_say_what_and_how_much() {
        let limits = ReadLimits::with_max_bytes(1 << 20);
        assert!(limits.check(1 << 20, || unreachable!()).is_ok());
        let msg = limits.check(3 << 29, || "the thing".into()).unwrap_err();
        assert!(
            msg.starts_with("the thing would need about 1.5 GiB"),
            "{msg}"
        );
        assert!(msg.contains("limit of 1.0 MiB"), "{msg}");
    }

    #[test]
    fn from_gib_refuses_nan_zero_and_negative() {
        for bad in [f64::NAN, 0.0, -1.0, f64::INFINITY] {
            assert!(
                matches!(
                    ReadLimits::from_gib(bad),
                    Err(ModelError::InvalidParameter {
                        name: "max_memory_gb",
                        ..
                    })
                ),
                "{bad}"
            );
        }
        assert_eq!(ReadLimits::from_gib(4.0).unwrap(), ReadLimits::default());
    }

    #[test]
    fn declared_bytes_grow_with_every_size() {
        let base = declared_bytes(10, 3, 2);
        assert!(declared_bytes(11, 3, 2) > base);
        assert!(declared_bytes(10, 4, 2) > base);
        assert!(declared_bytes(10, 3, 3) > base);
        // 10⁸ states need gigabytes even with one action and one observation.
        assert!(declared_bytes(100_000_000, 1, 1) > 4 << 30);
    }
}
