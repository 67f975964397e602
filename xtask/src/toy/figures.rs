//! Figures 8, 9, 10, 11 and 15 of the paper, from the measured data.

use std::path::Path;

use anyhow::{Context, Result};
use epca::{Compressor, ErrorRow, FittedModel};
use scenarios::heuristics::entropy;
use scenarios::toy::Support;

use crate::plot::{Figure, Panel, Series, SeriesStyle};
use crate::toy::{Measured, PolicyResult};

/// Which beliefs Figure 8 shows: the initial belief, then (when the sample
/// has them) a two-peaked belief that has localised, one certain of
/// corridor 0 and one certain of corridor 1.
pub fn sample_indices(m: &Measured) -> [usize; 4] {
    let n = m.beliefs.len();
    let w0 = |j: usize| m.big.corridor_probabilities(m.beliefs.belief(j))[0];
    let h0 = entropy(m.beliefs.belief(0));
    let find = |pred: &dyn Fn(usize) -> bool, fallback: usize| {
        (1..n).find(|&j| pred(j)).unwrap_or(fallback)
    };
    let bimodal = find(
        &|j| (w0(j) - 0.5).abs() < 1e-9 && entropy(m.beliefs.belief(j)) < h0 - 1.0,
        n / 4,
    );
    let first = find(&|j| w0(j) > 1.0 - 1e-9, n / 2);
    let second = find(&|j| w0(j) < 1e-9, 3 * n / 4);
    [0, bimodal, first, second]
}

/// The belief Figures 10 and 11 reconstruct (the localised two-peaked one).
pub fn example_index(m: &Measured) -> usize {
    sample_indices(m)[1]
}

/// Draws every figure into `out`.
pub fn draw_all(m: &Measured, out: &Path) -> Result<()> {
    fig08(m, out)?;
    fig09(m, out)?;
    fig10(m, out)?;
    fig11(m, out)?;
    fig15(m, out)
}

fn fig08(m: &Measured, out: &Path) -> Result<()> {
    let n = m.big.positions();
    let mut fig = Figure::new(
        format!(
            "Figure 8: sample beliefs (states 0-{}: corridor 0, {}-{}: corridor 1)",
            n - 1,
            n,
            2 * n - 1
        ),
        2,
    );
    let indices = sample_indices(m);
    let top = indices
        .iter()
        .flat_map(|&j| m.beliefs.belief(j).iter().copied())
        .fold(0.0, f64::max);
    for (k, j) in indices.into_iter().enumerate() {
        let title = if k == 0 {
            "(a) initial belief".to_string()
        } else {
            format!(
                "({}) belief {j} of {}",
                (b'a' + k as u8) as char,
                m.beliefs.len()
            )
        };
        fig = fig.panel(
            Panel::new(title, "state", "probability")
                .series(Series::profile("belief", m.beliefs.belief(j)))
                .y_range(0.0, 1.05 * top),
        );
    }
    fig.save(&out.join("fig08"))
}

fn rows<'a>(m: &'a Measured, method: &'a str) -> impl Iterator<Item = &'a ErrorRow> + 'a {
    m.compression.iter().filter(move |r| r.method == method)
}

fn error_series(m: &Measured, method: &str, label: &str, kl: bool) -> Series {
    let (x, y, e): (Vec<f64>, Vec<f64>, Vec<f64>) = rows(m, method).fold(
        (Vec::new(), Vec::new(), Vec::new()),
        |(mut x, mut y, mut e), r| {
            x.push(r.bases as f64);
            y.push(if kl { r.mean_kl } else { r.mean_l2 });
            e.push(if kl { r.std_kl } else { r.std_l2 });
            (x, y, e)
        },
    );
    Series::line_with_points(label, x, y).with_errors(e)
}

fn fig09(m: &Measured, out: &Path) -> Result<()> {
    Figure::new(
        "Figure 9: PCA reconstruction error on the sample beliefs (bars: one std)",
        2,
    )
    .panel(
        Panel::new(
            "(a) average squared L2 error",
            "number of bases",
            "squared L2",
        )
        .series(error_series(m, "pca", "PCA", false)),
    )
    .panel(
        Panel::new("(b) average KL divergence", "number of bases", "KL(b || r)")
            .series(error_series(m, "pca", "PCA", true)),
    )
    .save(&out.join("fig09"))
}

/// The model with `bases` bases, or the largest fitted when fewer were fitted.
fn with_bases<T>(models: &[T], bases: usize) -> (usize, &T) {
    let l = bases.min(models.len());
    (l, &models[l - 1])
}

fn training_column<M: FittedModel>(model: &M, j: usize) -> &[f64] {
    let l = model.n_bases();
    &model.training_coordinates()[j * l..(j + 1) * l]
}

fn fig10(m: &Measured, out: &Path) -> Result<()> {
    let j = example_index(m);
    let (l, pca) = with_bases(&m.pca, 10);
    let raw = pca.reconstruct_raw(training_column(pca, j))?;
    Figure::new(
        format!("Figure 10: a belief and its PCA reconstruction with {l} bases"),
        1,
    )
    .panel(
        Panel::new(format!("belief {j}"), "state", "probability")
            .series(Series::profile("original belief", m.beliefs.belief(j)))
            .series(
                Series::profile(format!("PCA, {l} bases (raw)"), &raw)
                    .with_style(SeriesStyle::Dashed),
            ),
    )
    .save(&out.join("fig10"))
}

/// The belief of Figures 10-11 and its E-PCA reconstructions with 3 and 4
/// bases (or the most bases fitted, when fewer), with the windows of panels
/// (c) and (d) and the largest absolute error in the low-probability window.
pub struct Example {
    /// Index of the belief.
    pub index: usize,
    /// Bases of the first reconstruction (3) and of the second (4).
    pub bases: (usize, usize),
    /// The two reconstructions.
    pub reconstructions: (Vec<f64>, Vec<f64>),
    /// States around the highest peak.
    pub peak_window: (f64, f64),
    /// States around the least likely state.
    pub low_window: (f64, f64),
    /// Largest |b − r| in the low window, for each reconstruction.
    pub low_errors: (f64, f64),
}

/// Computes the [`Example`] from the fitted E-PCA models.
pub fn example(m: &Measured) -> Result<Example> {
    let j = example_index(m);
    let b = m.beliefs.belief(j);
    let (l, epca) = with_bases(&m.epca, 3);
    let r = epca.reconstruct(training_column(epca, j))?;
    // The paper does not show 4 bases ("indistinguishable to the naked
    // eye"); we draw it beside the 3-basis reconstruction.
    let (l4, epca4) = with_bases(&m.epca, l + 1);
    let r4 = epca4.reconstruct(training_column(epca4, j))?;
    let n = b.len();
    let peak = (0..n)
        .max_by(|&a, &c| b[a].total_cmp(&b[c]))
        .context("empty belief")?;
    let low = (0..n)
        .min_by(|&a, &c| b[a].total_cmp(&b[c]))
        .context("empty belief")?;
    let window = |centre: usize, half: usize| {
        let lo = centre.saturating_sub(half);
        let hi = (centre + half).min(n - 1);
        (lo, hi)
    };
    let (pl, ph) = window(peak, 8);
    let (ll, lh) = window(low, 10);
    let max_error = |rec: &[f64]| (ll..=lh).map(|s| (b[s] - rec[s]).abs()).fold(0.0, f64::max);
    Ok(Example {
        index: j,
        bases: (l, l4),
        low_errors: (max_error(&r), max_error(&r4)),
        reconstructions: (r, r4),
        peak_window: (pl as f64, ph as f64),
        low_window: (ll as f64, lh as f64),
    })
}

fn fig11(m: &Measured, out: &Path) -> Result<()> {
    let ex = example(m)?;
    let j = ex.index;
    let b = m.beliefs.belief(j);
    let (l, l4) = ex.bases;
    let (r, r4) = (&ex.reconstructions.0, &ex.reconstructions.1);
    let (pl, ph) = ex.peak_window;
    let (ll, lh) = ex.low_window;
    let (e3, e4) = ex.low_errors;
    let kl = Panel::new(
        "(a) average KL divergence (bars: one std)",
        "number of bases",
        "KL(b || r)",
    )
    .series(error_series(m, "epca", "E-PCA", true))
    .series(error_series(m, "pca", "PCA", true))
    .log_y();
    let pair = |title: String| {
        Panel::new(title, "state", "probability")
            .series(Series::profile("original belief", b))
            .series(Series::profile(format!("E-PCA, {l} bases"), r).with_style(SeriesStyle::Dashed))
            .series(
                Series::profile(format!("E-PCA, {l4} bases"), r4).with_style(SeriesStyle::Dashed),
            )
    };
    Figure::new("Figure 11: E-PCA on the toy beliefs", 2)
        .panel(kl)
        .panel(pair(format!("(b) belief {j} and its E-PCA reconstruction")))
        .panel(pair("(c) near the peak".into()).x_range(pl, ph))
        .panel(
            pair(format!(
                "(d) low-probability region (max |error|: {l} bases {e3:.1e}, {l4} bases {e4:.1e})"
            ))
            .x_range(ll, lh)
            .log_y(),
        )
        .save(&out.join("fig11"))
}

fn policy_series(results: &[&PolicyResult], label: &str, span: (f64, f64), dashed: bool) -> Series {
    let half = |r: &PolicyResult| (r.row.ci95_high - r.row.ci95_low) / 2.0;
    if let [r] = results
        && r.row.bases.is_none()
    {
        // A heuristic does not depend on the bases: a flat solid line
        // without markers across the plot.
        return Series::line(label, vec![span.0, span.1], vec![r.row.mean_reward; 2])
            .with_errors(vec![half(r); 2]);
    }
    let x = results
        .iter()
        .map(|r| r.row.bases.unwrap_or(0) as f64)
        .collect();
    let y = results.iter().map(|r| r.row.mean_reward).collect();
    let e = results.iter().map(|r| half(r)).collect();
    let series = match (results.len(), dashed) {
        (1, _) => Series::points(label, x, y),
        (_, true) => Series::dashed(label, x, y),
        (_, false) => Series::line_with_points(label, x, y),
    };
    series.with_errors(e)
}

fn fig15(m: &Measured, out: &Path) -> Result<()> {
    let bases: Vec<f64> = m.settings.policy.bases.iter().map(|&b| b as f64).collect();
    let lo = bases.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = bases.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    let of = |name: &str| {
        m.policy
            .iter()
            .filter(|r| r.row.controller == name)
            .collect::<Vec<_>>()
    };
    let mut panel = Panel::new(
        format!(
            "mean reward, {} trials (95% CI); with markers: paper's controller; dashed: lookahead",
            m.settings.policy.trials
        ),
        "number of bases",
        "reward",
    );
    for (name, label, dashed) in [
        ("epca", "E-PCA (paper's controller)", false),
        ("pca", "PCA (paper's controller)", false),
        ("epca-lookahead", "E-PCA, lookahead on exact belief", true),
        ("pca-lookahead", "PCA, lookahead on exact belief", true),
        ("ml", "ML heuristic", false),
        ("amdp", "AMDP heuristic", false),
        ("entropy", "entropy heuristic", false),
        ("qmdp", "QMDP", false),
        ("perseus", "point-based baseline (Perseus)", false),
    ] {
        let results = of(name);
        if !results.is_empty() {
            panel = panel.series(policy_series(&results, label, span, dashed));
        }
    }
    Figure::new(
        format!(
            "Figure 15: 40-state toy; support: {}",
            support_name(m.settings.policy.support, m.settings.policy.grid_points)
        ),
        1,
    )
    .panel_size(1200, 700)
    .panel(panel.x_range(span.0 - 0.25, span.1 + 0.25))
    .save(&out.join("fig15"))
}

/// How the support points B̃* of `policy.csv` were chosen, in words.
pub fn support_name(support: Support, points: usize) -> String {
    match support {
        Support::Grid => format!("regular grid <= {points} nodes, multilinear"),
        Support::Training => format!("<= {points} training beliefs + b0, 1-NN"),
        Support::Both => format!("<= {points} grid nodes + training beliefs, 1-NN"),
    }
}
