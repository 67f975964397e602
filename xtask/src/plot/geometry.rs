//! The plotting arithmetic that needs no drawing backend: which points are
//! drawable, automatic axis ranges, clipping to the axes, error-bar extents,
//! legend placement and tick labels.
//!
//! "Plot space" is `(x, y)` on a linear axis and `(x, log10 y)` on a log
//! axis: straight lines on screen are straight there, so clipping is exact.

use super::{Panel, Series};

/// Fraction of the data span added on each side of an automatic range.
const MARGIN: f64 = 0.05;

/// The ranges of a panel's axes and whether y is logarithmic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Axes {
    /// `(low, high)` of the x axis, in data units.
    pub x: (f64, f64),
    /// `(low, high)` of the y axis, in data units (positive when `log_y`).
    pub y: (f64, f64),
    /// Whether the y axis is logarithmic.
    pub log_y: bool,
}

/// A vertical error bar ready to draw: `x`, the visible `low..high` extent,
/// and whether each end was cut by the axes (a cut end gets no cap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ErrorBarSpan {
    /// Abscissa of the bar.
    pub x: f64,
    /// Visible lower end.
    pub low: f64,
    /// Visible upper end.
    pub high: f64,
    /// The lower end was cut at the bottom of the axis.
    pub low_cut: bool,
    /// The upper end was cut at the top of the axis.
    pub high_cut: bool,
}

/// The visible part of a clipped segment, in data units.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    /// First visible point.
    start: (f64, f64),
    /// Last visible point.
    end: (f64, f64),
    /// The segment was cut before `start`.
    start_cut: bool,
    /// The segment was cut after `end`.
    end_cut: bool,
}

/// A corner of the plotting area, for the legend box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Corner {
    /// Top right (preferred).
    UpperRight,
    /// Top left.
    UpperLeft,
    /// Bottom right.
    LowerRight,
    /// Bottom left.
    LowerLeft,
}

impl Axes {
    /// The panel's fixed ranges, or ranges fitted to its drawable data (and
    /// error bars) with a [`MARGIN`]; with a fixed x range only the points
    /// inside it set the y range, so a close-up scales to what it shows.
    pub fn for_panel(panel: &Panel) -> Self {
        let log_y = panel.log_y;
        let drawable = |x: f64, y: f64| drawable(log_y, x, y);
        let x = panel.x_range.unwrap_or_else(|| {
            let xs = panel
                .series
                .iter()
                .flat_map(|s| s.x.iter().zip(&s.y))
                .filter(|&(&x, &y)| drawable(x, y))
                .map(|(&x, _)| x);
            pad(xs, false)
        });
        let y = panel.y_range.unwrap_or_else(|| {
            let in_x = |px: f64| px >= x.0 && px <= x.1;
            let ys = panel.series.iter().flat_map(|s| {
                (0..s.y.len()).flat_map(move |i| {
                    let (px, py) = (s.x[i], s.y[i]);
                    let e = s.y_err.as_ref().map_or(f64::NAN, |err| err[i]);
                    let visible = drawable(px, py) && in_x(px);
                    let extent = if e.is_finite() {
                        [py, py - e, py + e]
                    } else {
                        [py; 3]
                    };
                    extent
                        .into_iter()
                        .filter(move |v| visible && drawable(px, *v))
                })
            });
            pad(ys, log_y)
        });
        Self { x, y, log_y }
    }

    /// `y` in plot space.
    fn ty(&self, y: f64) -> f64 {
        if self.log_y { y.log10() } else { y }
    }

    /// Plot-space `ty` back in data units.
    fn inv_ty(&self, ty: f64) -> f64 {
        if self.log_y { 10f64.powf(ty) } else { ty }
    }

    /// Whether `(x, y)` can be placed on these axes at all: both finite, and
    /// `y > 0` on a log axis.
    pub fn drawable(&self, x: f64, y: f64) -> bool {
        drawable(self.log_y, x, y)
    }

    /// Whether a drawable point lies inside the ranges.
    pub fn contains(&self, (x, y): (f64, f64)) -> bool {
        self.drawable(x, y) && x >= self.x.0 && x <= self.x.1 && y >= self.y.0 && y <= self.y.1
    }

    /// Position of a drawable point in the unit square of the plotting area
    /// (0 at the left/bottom, 1 at the right/top).
    fn unit(&self, (x, y): (f64, f64)) -> (f64, f64) {
        let (ylo, yhi) = (self.ty(self.y.0), self.ty(self.y.1));
        (
            (x - self.x.0) / (self.x.1 - self.x.0),
            (self.ty(y) - ylo) / (yhi - ylo),
        )
    }

    /// The parts of the polyline through `points` (all drawable) that lie
    /// inside the axes, each a polyline of at least two points.
    pub fn clip_polyline(&self, points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
        let mut parts = Vec::new();
        let mut current: Vec<(f64, f64)> = Vec::new();
        for pair in points.windows(2) {
            match self.clip_segment(pair[0], pair[1]) {
                Some(piece) => {
                    if current.is_empty() || piece.start_cut {
                        flush(&mut current, &mut parts);
                        current.push(piece.start);
                    }
                    current.push(piece.end);
                    if piece.end_cut {
                        flush(&mut current, &mut parts);
                    }
                }
                None => flush(&mut current, &mut parts),
            }
        }
        flush(&mut current, &mut parts);
        parts
    }

    /// Liang–Barsky clipping of the segment `a`–`b` in plot space: the
    /// visible part in data units, or `None` if none is visible.
    fn clip_segment(&self, a: (f64, f64), b: (f64, f64)) -> Option<Piece> {
        let (ax, ay, bx, by) = (a.0, self.ty(a.1), b.0, self.ty(b.1));
        let (ylo, yhi) = (self.ty(self.y.0), self.ty(self.y.1));
        let (dx, dy) = (bx - ax, by - ay);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-dx, ax - self.x.0),
            (dx, self.x.1 - ax),
            (-dy, ay - ylo),
            (dy, yhi - ay),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else if p < 0.0 {
                t0 = t0.max(q / p);
            } else {
                t1 = t1.min(q / p);
            }
        }
        if t0 > t1 {
            return None;
        }
        let at = |t: f64| {
            if t == 0.0 {
                a
            } else if t == 1.0 {
                b
            } else {
                (ax + t * dx, self.inv_ty(ay + t * dy))
            }
        };
        Some(Piece {
            start: at(t0),
            end: at(t1),
            start_cut: t0 > 0.0,
            end_cut: t1 < 1.0,
        })
    }

    /// The visible part of the bar `y - err ..= y + err` at `x`, or `None`
    /// when the point is not drawable, `err` is not finite, or the bar is
    /// outside the axes. On a log axis a lower end at or below zero is
    /// clamped to the bottom of the axis.
    pub fn error_bar(&self, x: f64, y: f64, err: f64) -> Option<ErrorBarSpan> {
        if !self.drawable(x, y) || !err.is_finite() || x < self.x.0 || x > self.x.1 {
            return None;
        }
        let (low, high) = (y - err, y + err);
        if high < self.y.0 || low > self.y.1 {
            return None;
        }
        Some(ErrorBarSpan {
            x,
            low: low.max(self.y.0),
            high: high.min(self.y.1),
            low_cut: low < self.y.0,
            high_cut: high > self.y.1,
        })
    }

    /// Where to put a legend box of `size` (width, height as fractions of
    /// the plotting area) so it covers none of `points` (drawable points and
    /// samples along lines, in data units): the first free corner of upper
    /// right, upper left, lower right, lower left. When every corner is
    /// taken and `can_grow` (the y range is automatic), the top of the y
    /// axis is raised until the data sit below the legend, which then goes
    /// upper right; otherwise the least covered corner is used.
    pub fn place_legend(
        &mut self,
        points: &[(f64, f64)],
        size: (f64, f64),
        can_grow: bool,
    ) -> Corner {
        const CORNERS: [Corner; 4] = [
            Corner::UpperRight,
            Corner::UpperLeft,
            Corner::LowerRight,
            Corner::LowerLeft,
        ];
        const GAP: f64 = 0.02;
        let (w, h) = (size.0 + GAP, size.1 + GAP);
        let mut counts = [0usize; 4];
        for &p in points.iter().filter(|&&p| self.contains(p)) {
            let (u, v) = self.unit(p);
            let (right, left, top, bottom) = (u >= 1.0 - w, u <= w, v >= 1.0 - h, v <= h);
            for (count, hit) in
                counts
                    .iter_mut()
                    .zip([right && top, left && top, right && bottom, left && bottom])
            {
                *count += usize::from(hit);
            }
        }
        let best = (0..4).min_by_key(|&i| (counts[i], i)).unwrap_or(0);
        let keep = 1.0 - h - GAP;
        if counts[best] > 0 && can_grow && keep >= 0.4 {
            let (lo, hi) = (self.ty(self.y.0), self.ty(self.y.1));
            self.y.1 = self.inv_ty(lo + (hi - lo) / keep);
            return Corner::UpperRight;
        }
        CORNERS[best]
    }
}

/// Most integers an x axis labels one by one.
const MAX_INTEGER_TICKS: usize = 20;

/// When every drawable x of `panel` is a whole number (numbers of bases,
/// say) and at most [`MAX_INTEGER_TICKS`] integers fit in `x`, that count:
/// asked for this many labels, plotters labels each integer and no fraction.
pub(super) fn integer_ticks(panel: &Panel, axes: &Axes) -> Option<usize> {
    let mut xs = panel
        .series
        .iter()
        .flat_map(|s| s.x.iter().zip(&s.y))
        .filter(|&(&x, &y)| axes.drawable(x, y))
        .map(|(&x, _)| x)
        .peekable();
    xs.peek()?;
    if !xs.all(|x| x.fract() == 0.0) {
        return None;
    }
    let count = (axes.x.1.floor() - axes.x.0.ceil() + 1.0).max(0.0) as usize;
    (1..=MAX_INTEGER_TICKS).contains(&count).then_some(count)
}

/// Moves `current` into `parts` if it is a polyline (two points or more),
/// leaving it empty.
fn flush(current: &mut Vec<(f64, f64)>, parts: &mut Vec<Vec<(f64, f64)>>) {
    if current.len() >= 2 {
        parts.push(std::mem::take(current));
    } else {
        current.clear();
    }
}

/// Whether `(x, y)` is finite (and `y > 0` when `log_y`).
fn drawable(log_y: bool, x: f64, y: f64) -> bool {
    x.is_finite() && y.is_finite() && (!log_y || y > 0.0)
}

/// The maximal runs of consecutive points of `series` that pass `keep`, in
/// order; a point that fails breaks the line.
pub(super) fn runs(series: &Series, keep: impl Fn(f64, f64) -> bool) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut current = Vec::new();
    for (&x, &y) in series.x.iter().zip(&series.y) {
        if keep(x, y) {
            current.push((x, y));
        } else if !current.is_empty() {
            runs.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        runs.push(current);
    }
    runs
}

/// The range of `values` widened by [`MARGIN`] of its span on each side (in
/// decades when `log`); a single value gets a span of its own and no values
/// give `(0, 1)` (`(1, 10)` on a log axis).
fn pad(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let to = |v: f64| if log { v.log10() } else { v };
    let from = |t: f64| if log { 10f64.powf(t) } else { t };
    let (lo, hi) = values
        .map(to)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return if log { (1.0, 10.0) } else { (0.0, 1.0) };
    }
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    let pad = if span > 1e-12 * scale {
        MARGIN * span
    } else if log {
        0.5
    } else if scale > 0.0 {
        0.1 * scale
    } else {
        1.0
    };
    (from(lo - pad), from(hi + pad))
}

/// A tick-label formatter for a linear axis over `range`: plain decimals
/// with one place more than ticks a tenth of the span apart need (trailing
/// zeros dropped), or
/// scientific notation when the values are very large or very small.
pub(super) fn linear_ticks(range: (f64, f64)) -> impl Fn(&f64) -> String {
    let scale = range.0.abs().max(range.1.abs());
    let step = (range.1 - range.0) / 10.0;
    let places = (1.0 - step.log10().floor()).clamp(0.0, 12.0) as usize;
    let scientific = !(1e-3..1e5).contains(&scale);
    let digits = (1.0 + scale.log10().floor() - step.log10().floor()).clamp(0.0, 12.0) as usize;
    move |&v| {
        if v.abs() < step * 1e-6 {
            "0".to_string()
        } else if scientific {
            scientific_label(v, digits)
        } else {
            trim_zeros(format!("{v:.places$}"))
        }
    }
}

/// A tick-label formatter for a log axis: values from 0.001 to 99999
/// written out (`0.02`, `100`), others in scientific notation (`1e-9`,
/// `2.5e-9`), with up to three significant digits.
pub(super) fn log_ticks(v: &f64) -> String {
    let exponent = v.log10().floor();
    if (-3.0..=4.0).contains(&exponent) {
        let places = (2.0 - exponent).max(0.0) as usize;
        trim_zeros(format!("{v:.places$}"))
    } else {
        scientific_label(*v, 2)
    }
}

/// `v` as `m.mme-k` with `digits` places in the mantissa, trailing zeros dropped.
fn scientific_label(v: f64, digits: usize) -> String {
    let text = format!("{v:.digits$e}");
    match text.split_once('e') {
        Some((mantissa, exponent)) => format!("{}e{exponent}", trim_zeros(mantissa.to_string())),
        None => text,
    }
}

/// Drops trailing zeros after a decimal point, and the point if it is last.
fn trim_zeros(text: String) -> String {
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axes(x: (f64, f64), y: (f64, f64), log_y: bool) -> Axes {
        Axes { x, y, log_y }
    }

    #[test]
    fn auto_range_covers_data_and_errors_with_margin() {
        let panel = Panel::new("p", "x", "y").series(
            Series::line(
                "s",
                vec![1.0, 2.0, f64::NAN, 3.0],
                vec![0.0, 10.0, 99.0, 5.0],
            )
            .with_errors(vec![1.0, 2.0, 0.0, f64::NAN]),
        );
        let a = Axes::for_panel(&panel);
        // x: 1..3 (the NaN x is skipped) padded by 5% of 2 on each side.
        assert!(
            (a.x.0 - 0.9).abs() < 1e-12 && (a.x.1 - 3.1).abs() < 1e-12,
            "{a:?}"
        );
        // y: -1 (0 - 1) .. 12 (10 + 2), padded by 5% of 13; 99 belongs to a NaN x.
        assert!(
            (a.y.0 - (-1.65)).abs() < 1e-12 && (a.y.1 - 12.65).abs() < 1e-12,
            "{a:?}"
        );
    }

    #[test]
    fn log_range_skips_non_positive_values() {
        let panel = Panel::new("p", "x", "y")
            .log_y()
            .series(Series::line(
                "s",
                vec![0.0, 1.0, 2.0, 3.0],
                vec![-1.0, 0.0, 1e-4, 1e-2],
            ))
            .series(Series::points("e", vec![5.0], vec![f64::INFINITY]));
        let a = Axes::for_panel(&panel);
        assert!(a.y.0 > 0.0 && a.y.0 < 1e-4 && a.y.1 > 1e-2, "{a:?}");
        // Two decades padded by 0.1 decade each side.
        assert!((a.y.0.log10() + 4.1).abs() < 1e-9 && (a.y.1.log10() + 1.9).abs() < 1e-9);
        // Only x = 2 and 3 are drawable.
        assert!(
            (a.x.0 - 1.95).abs() < 1e-12 && (a.x.1 - 3.05).abs() < 1e-12,
            "{a:?}"
        );
    }

    #[test]
    fn fixed_x_range_fits_y_to_visible_points() {
        let y: Vec<f64> = (0..100).map(|i| if i < 50 { 1.0 } else { 1e-9 }).collect();
        let panel = Panel::new("p", "x", "y")
            .series(Series::profile("b", &y))
            .x_range(60.0, 70.0)
            .log_y();
        let a = Axes::for_panel(&panel);
        assert_eq!(a.x, (60.0, 70.0));
        assert!(a.y.1 < 1e-8 && a.y.0 > 1e-10, "{a:?}");
    }

    #[test]
    fn degenerate_and_empty_ranges() {
        assert_eq!(pad(std::iter::empty(), false), (0.0, 1.0));
        assert_eq!(pad(std::iter::empty(), true), (1.0, 10.0));
        assert_eq!(pad([0.0, 0.0].into_iter(), false), (-1.0, 1.0));
        let (lo, hi) = pad([2.0].into_iter(), false);
        assert!((lo - 1.8).abs() < 1e-12 && (hi - 2.2).abs() < 1e-12);
        let (lo, hi) = pad([1e-3].into_iter(), true);
        assert!((lo.log10() + 3.5).abs() < 1e-9 && (hi.log10() + 2.5).abs() < 1e-9);
    }

    #[test]
    fn runs_break_at_undrawable_points() {
        let s = Series::line(
            "s",
            vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0],
            vec![1.0, f64::NAN, 2.0, 3.0, -1.0, 4.0],
        );
        let log = |x: f64, y: f64| drawable(true, x, y);
        assert_eq!(
            runs(&s, log),
            vec![
                vec![(0.0, 1.0)],
                vec![(2.0, 2.0), (3.0, 3.0)],
                vec![(5.0, 4.0)]
            ]
        );
        let linear = |x: f64, y: f64| drawable(false, x, y);
        assert_eq!(runs(&s, linear).len(), 2);
        assert!(runs(&Series::line("e", vec![], vec![]), linear).is_empty());
    }

    #[test]
    fn clipping_cuts_segments_at_the_box() {
        let a = axes((0.0, 10.0), (0.0, 1.0), false);
        // Up out of the box and back: two pieces, each ending on the top edge.
        let parts = a.clip_polyline(&[(0.0, 0.5), (2.0, 1.5), (4.0, 0.5), (6.0, 0.5)]);
        assert_eq!(parts.len(), 2, "{parts:?}");
        assert_eq!(parts[0], vec![(0.0, 0.5), (1.0, 1.0)]);
        assert_eq!(parts[1], vec![(3.0, 1.0), (4.0, 0.5), (6.0, 0.5)]);
        // Entirely outside: nothing.
        assert!(a.clip_polyline(&[(0.0, 2.0), (10.0, 3.0)]).is_empty());
        // Every output point is inside the box.
        for p in parts.iter().flatten() {
            assert!(p.0 >= 0.0 && p.0 <= 10.0 && p.1 >= 0.0 && p.1 <= 1.0 + 1e-12);
        }
    }

    #[test]
    fn clipping_is_straight_in_log_space() {
        let a = axes((0.0, 2.0), (1e-3, 1.0), true);
        // From 1e-6 to 1 over x 0..2: log10 rises 3 decades per unit, so the
        // line enters the axis (1e-3) at x = 1.
        let parts = a.clip_polyline(&[(0.0, 1e-6), (2.0, 1.0)]);
        assert_eq!(parts.len(), 1);
        let (x, y) = parts[0][0];
        assert!(
            (x - 1.0).abs() < 1e-12 && (y - 1e-3).abs() < 1e-15,
            "{parts:?}"
        );
        assert_eq!(parts[0][1], (2.0, 1.0));
    }

    /// Every pair of points from a grid around and inside the axes: the
    /// clipped piece lies inside, on the original segment, keeps endpoints
    /// that were inside, and is `None` only for segments that miss the box.
    fn check_clipping_sweep(a: Axes, xs: &[f64], ys: &[f64]) {
        let grid: Vec<(f64, f64)> = xs
            .iter()
            .flat_map(|&x| ys.iter().map(move |&y| (x, y)))
            .collect();
        let plot = |p: (f64, f64)| (p.0, a.ty(p.1));
        let (ylo, yhi) = (a.ty(a.y.0), a.ty(a.y.1));
        let inside = |(x, ty): (f64, f64), tol: f64| {
            x >= a.x.0 - tol && x <= a.x.1 + tol && ty >= ylo - tol && ty <= yhi + tol
        };
        for &p in &grid {
            for &q in &grid {
                let (pp, qq) = (plot(p), plot(q));
                match a.clip_segment(p, q) {
                    Some(piece) => {
                        for end in [piece.start, piece.end] {
                            let e = plot(end);
                            assert!(inside(e, 1e-9), "{p:?}-{q:?} gave {end:?} outside");
                            let cross = (qq.0 - pp.0) * (e.1 - pp.1) - (qq.1 - pp.1) * (e.0 - pp.0);
                            assert!(cross.abs() < 1e-9, "{end:?} is off {p:?}-{q:?}");
                        }
                        assert_eq!(piece.start == p, !piece.start_cut, "{p:?}-{q:?}");
                        assert_eq!(piece.end == q, !piece.end_cut, "{p:?}-{q:?}");
                        if inside(pp, 0.0) {
                            assert_eq!(piece.start, p);
                        }
                        if inside(qq, 0.0) {
                            assert_eq!(piece.end, q);
                        }
                    }
                    None => {
                        for k in 0..=200 {
                            let t = f64::from(k) / 200.0;
                            let m = (pp.0 + t * (qq.0 - pp.0), pp.1 + t * (qq.1 - pp.1));
                            assert!(!inside(m, -1e-9), "{p:?}-{q:?} crosses the box at {m:?}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn clipping_sweep_linear() {
        let a = axes((0.0, 4.0), (-1.0, 1.0), false);
        check_clipping_sweep(a, &[-2.0, 0.0, 1.5, 4.0, 6.0], &[-3.0, -1.0, 0.2, 1.0, 2.5]);
    }

    #[test]
    fn clipping_sweep_log() {
        let a = axes((0.0, 4.0), (1e-2, 1.0), true);
        check_clipping_sweep(
            a,
            &[-2.0, 0.0, 1.5, 4.0, 6.0],
            &[1e-5, 1e-2, 0.1, 1.0, 30.0],
        );
    }

    #[test]
    fn error_bars_clamp_and_mark_cuts() {
        let log = axes((0.0, 10.0), (1e-3, 1.0), true);
        let bar = log.error_bar(1.0, 0.01, 0.05).unwrap();
        assert_eq!((bar.low, bar.high), (1e-3, 0.060000000000000005));
        assert!(bar.low_cut && !bar.high_cut);
        assert!(
            log.error_bar(1.0, 0.0, 0.05).is_none(),
            "y = 0 on a log axis"
        );
        assert!(log.error_bar(1.0, 0.5, f64::NAN).is_none());
        assert!(log.error_bar(11.0, 0.5, 0.1).is_none(), "outside x");
        let linear = axes((0.0, 10.0), (0.0, 1.0), false);
        let bar = linear.error_bar(5.0, 0.5, 0.2).unwrap();
        assert!((bar.low - 0.3).abs() < 1e-12 && (bar.high - 0.7).abs() < 1e-12);
        assert!(!bar.low_cut && !bar.high_cut);
        assert!(linear.error_bar(5.0, 3.0, 1.0).is_none(), "entirely above");
    }

    #[test]
    fn legend_avoids_the_data() {
        let size = (0.3, 0.2);
        let mut a = axes((0.0, 1.0), (0.0, 1.0), false);
        // A line falling from top left to bottom right leaves the upper right free.
        let falling: Vec<_> = (0..=20)
            .map(|i| (f64::from(i) / 20.0, 1.0 - f64::from(i) / 20.0))
            .collect();
        assert_eq!(a.place_legend(&falling, size, true), Corner::UpperRight);
        // Rising: upper right taken, upper left free.
        let rising: Vec<_> = falling.iter().map(|&(x, y)| (x, 1.0 - y)).collect();
        assert_eq!(a.place_legend(&rising, size, true), Corner::UpperLeft);
        // Data in both upper corners and the lower left: lower right.
        let busy = [(0.1, 0.9), (0.9, 0.9), (0.1, 0.1)];
        assert_eq!(a.place_legend(&busy, size, true), Corner::LowerRight);
        assert_eq!(a.y, (0.0, 1.0), "a free corner needs no room");
    }

    #[test]
    fn legend_makes_room_above_the_data_when_all_corners_are_taken() {
        let corners = [(0.05, 0.95), (0.95, 0.95), (0.05, 0.05), (0.95, 0.05)];
        let mut fixed = axes((0.0, 1.0), (0.0, 1.0), false);
        assert_eq!(
            fixed.place_legend(&corners, (0.3, 0.2), false),
            Corner::UpperRight
        );
        assert_eq!(fixed.y, (0.0, 1.0), "a fixed range is kept");
        let mut grown = axes((0.0, 1.0), (0.0, 1.0), false);
        assert_eq!(
            grown.place_legend(&corners, (0.3, 0.2), true),
            Corner::UpperRight
        );
        // The data now fill the bottom 76% and the legend box (22%) is free.
        assert!((grown.y.1 - 1.0 / 0.76).abs() < 1e-12, "{grown:?}");
        let moved: Vec<_> = corners.iter().map(|&p| grown.unit(p).1).collect();
        assert!(moved.iter().all(|&v| v <= 0.76 + 1e-12), "{moved:?}");
        // On a log axis the room is made in decades.
        let mut log = axes((0.0, 1.0), (1e-4, 1.0), true);
        let points = [(0.95, 0.9), (0.05, 0.9), (0.05, 2e-4), (0.95, 2e-4)];
        log.place_legend(&points, (0.3, 0.2), true);
        assert!(
            (log.y.1.log10() - (-4.0 + 4.0 / 0.76)).abs() < 1e-9,
            "{log:?}"
        );
    }

    #[test]
    fn whole_number_x_gets_integer_ticks() {
        let bases: Vec<f64> = (1..=15).map(f64::from).collect();
        let panel = Panel::new("p", "x", "y").series(Series::line("s", bases, vec![1.0; 15]));
        assert_eq!(integer_ticks(&panel, &Axes::for_panel(&panel)), Some(15));
        let half =
            Panel::new("p", "x", "y").series(Series::line("s", vec![1.0, 1.5], vec![1.0; 2]));
        assert_eq!(integer_ticks(&half, &Axes::for_panel(&half)), None);
        let states = Panel::new("p", "x", "y").series(Series::profile("b", &[0.005; 200]));
        assert_eq!(
            integer_ticks(&states, &Axes::for_panel(&states)),
            None,
            "too many"
        );
        let empty = Panel::new("p", "x", "y");
        assert_eq!(integer_ticks(&empty, &Axes::for_panel(&empty)), None);
    }

    #[test]
    fn tick_labels_are_short() {
        let f = linear_ticks((0.0, 1.0));
        assert_eq!(f(&0.30000000000000004), "0.3");
        assert_eq!(f(&1.0), "1");
        assert_eq!(f(&1e-17), "0");
        let f = linear_ticks((0.0, 15.0));
        assert_eq!(f(&5.0), "5");
        let f = linear_ticks((0.0, 6e-4));
        assert_eq!(f(&2e-4), "2e-4");
        assert_eq!(f(&2.5e-4), "2.5e-4");
        assert_eq!(log_ticks(&1e-9), "1e-9");
        assert_eq!(log_ticks(&0.01), "0.01");
        assert_eq!(log_ticks(&100.0), "100");
        assert_eq!(log_ticks(&1e6), "1e6");
        assert_eq!(log_ticks(&2.5e-9), "2.5e-9");
        assert_eq!(log_ticks(&0.0125), "0.0125");
        assert_eq!(log_ticks(&0.35000000000000003), "0.35");
    }
}
