//! A logarithmic plotters coordinate whose ticks read well over any span:
//! powers of ten over many decades, 1-2-5 or 1…9 times powers of ten over a
//! few, and evenly spaced values inside less than a decade (where plotters'
//! own log coordinate gives one or no label).

use super::geometry::log_ticks;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use std::ops::Range;

/// Bold ticks wanted at least, before falling back to a finer tick set.
const MIN_TICKS: usize = 3;

/// The interval `low..high` (both positive) on a log10 scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LogAxis {
    low: f64,
    high: f64,
}

/// Which rule placed the bold ticks, so the light grid can be one step finer.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Ticks {
    /// Every `k`-th power of ten.
    Powers(u32),
    /// 1, 2 and 5 times powers of ten.
    OneTwoFive,
    /// 1 to 9 times powers of ten.
    AllDigits,
    /// Multiples of a linear step.
    Linear(f64),
}

impl LogAxis {
    /// The axis over `low..high`; the caller guarantees `0 < low < high`.
    pub fn new(low: f64, high: f64) -> Self {
        Self { low, high }
    }

    /// The bold tick rule: the coarsest that gives at least [`MIN_TICKS`]
    /// ticks, thinned powers of ten when even those exceed `max`.
    fn bold_rule(&self, max: usize) -> Ticks {
        let max = max.max(2);
        let powers = self.values(Ticks::Powers(1)).len();
        if powers >= MIN_TICKS {
            return Ticks::Powers(powers.div_ceil(max).max(1) as u32);
        }
        for rule in [Ticks::OneTwoFive, Ticks::AllDigits] {
            let n = self.values(rule).len();
            if n >= MIN_TICKS && n <= max {
                return rule;
            }
        }
        Ticks::Linear(nice_step((self.high - self.low) / 5.0))
    }

    /// The light grid rule one step finer than `bold`.
    fn light_rule(bold: Ticks) -> Ticks {
        match bold {
            Ticks::Powers(1) => Ticks::AllDigits,
            Ticks::Powers(_) => Ticks::Powers(1),
            Ticks::OneTwoFive | Ticks::AllDigits => Ticks::AllDigits,
            Ticks::Linear(step) => Ticks::Linear(nice_step(step / 4.0)),
        }
    }

    /// The values of `rule` inside the axis, ascending.
    fn values(&self, rule: Ticks) -> Vec<f64> {
        let inside = |v: &f64| *v >= self.low * (1.0 - 1e-12) && *v <= self.high * (1.0 + 1e-12);
        let first = self.low.log10().floor() as i32;
        let last = self.high.log10().ceil() as i32;
        let decades = first..=last;
        let scaled = |mantissas: &'static [f64]| {
            decades
                .clone()
                .flat_map(move |e| mantissas.iter().map(move |m| m * 10f64.powi(e)))
                .filter(inside)
                .collect()
        };
        match rule {
            Ticks::Powers(k) => decades
                .filter(|e| e.rem_euclid(k as i32) == 0)
                .map(|e| 10f64.powi(e))
                .filter(inside)
                .collect(),
            Ticks::OneTwoFive => scaled(&[1.0, 2.0, 5.0]),
            Ticks::AllDigits => scaled(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]),
            Ticks::Linear(step) => {
                let start = (self.low / step).ceil() as i64;
                let end = (self.high / step).floor() as i64;
                (start..=end)
                    .map(|i| i as f64 * step)
                    .filter(inside)
                    .collect()
            }
        }
    }
}

/// The smallest of 1, 2 or 5 times a power of ten at least `raw`.
fn nice_step(raw: f64) -> f64 {
    let base = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * base)
        .find(|s| *s >= raw * (1.0 - 1e-12))
        .unwrap_or(10.0 * base)
}

impl Ranged for LogAxis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let (lo, hi) = (self.low.log10(), self.high.log10());
        let t = (value.max(f64::MIN_POSITIVE).log10() - lo) / (hi - lo);
        let pixels = f64::from(limit.1 - limit.0) * t;
        limit.0 + pixels.round().clamp(-1e9, 1e9) as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        let bold = self.bold_rule(hint.bold_points());
        if !hint.weight().allow_light_points() {
            return self.values(bold);
        }
        let light = self.values(Self::light_rule(bold));
        if light.len() <= hint.max_num_points() {
            light
        } else {
            self.values(bold)
        }
    }

    fn range(&self) -> Range<f64> {
        self.low..self.high
    }
}

impl ValueFormatter<f64> for LogAxis {
    fn format(value: &f64) -> String {
        log_ticks(value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::coord::ranged1d::{BoldPoints, LightPoints};

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| (x - y).abs() <= 1e-9 * y.abs())
    }

    #[test]
    fn many_decades_get_thinned_powers() {
        let axis = LogAxis::new(3e-11, 40.0);
        assert!(close(
            &axis.key_points(BoldPoints(20)),
            &[
                1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0
            ]
        ));
        // At most 6 labels: every second power.
        let thinned = axis.key_points(BoldPoints(6));
        assert!(
            close(&thinned, &[1e-10, 1e-8, 1e-6, 1e-4, 1e-2, 1.0]),
            "{thinned:?}"
        );
    }

    #[test]
    fn two_decades_get_one_two_five() {
        let axis = LogAxis::new(0.07, 4.5);
        let ticks = axis.key_points(BoldPoints(10));
        assert!(close(&ticks, &[0.1, 0.2, 0.5, 1.0, 2.0]), "{ticks:?}");
        let light = axis.key_points(LightPoints::new(10, 100));
        assert_eq!(
            light.len(),
            3 + 9 + 4,
            "0.07..0.09, 0.1..0.9, 1..4: {light:?}"
        );
    }

    #[test]
    fn one_decade_gets_one_two_five() {
        let ticks = LogAxis::new(1.5e-9, 2.3e-8).key_points(BoldPoints(10));
        assert!(close(&ticks, &[2e-9, 5e-9, 1e-8, 2e-8]), "{ticks:?}");
    }

    #[test]
    fn under_a_decade_gets_linear_ticks() {
        // Span 0.16: a fifth is 0.032, rounded up to the nice step 0.05.
        let ticks = LogAxis::new(0.31, 0.47).key_points(BoldPoints(10));
        assert!(close(&ticks, &[0.35, 0.4, 0.45]), "{ticks:?}");
        let light = LogAxis::new(0.31, 0.47).key_points(LightPoints::new(10, 100));
        // A quarter of 0.05 rounds up to 0.02: 0.32, 0.34, ..., 0.46.
        assert_eq!(light.len(), 8, "{light:?}");
    }

    #[test]
    fn map_is_logarithmic() {
        let axis = LogAxis::new(1e-3, 10.0);
        assert_eq!(axis.map(&1e-3, (0, 400)), 0);
        assert_eq!(axis.map(&10.0, (0, 400)), 400);
        assert_eq!(axis.map(&0.1, (0, 400)), 200);
        // Screen y grows downwards: plotters passes (bottom, top).
        assert_eq!(axis.map(&0.01, (400, 0)), 300);
    }

    #[test]
    fn nice_steps() {
        assert_eq!(nice_step(0.03), 0.05);
        assert_eq!(nice_step(1.0), 1.0);
        assert_eq!(nice_step(1.01), 2.0);
        assert_eq!(nice_step(6e-9), 1e-8);
    }
}
