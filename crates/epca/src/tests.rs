//! Crate-internal tests of the fit: convexity of the blocks, analytic
//! derivatives against finite differences, and the batched sweep against
//! the straightforward one.

use proptest::prelude::*;

use crate::batched::Sweep;
use crate::family::{Exponential, Family, Gaussian};
use crate::problem::{Problem, State};
use crate::unbatched::{column_objective, column_system, row_objective, row_system};
use crate::{Distributions, Epca, IterationReport};

/// A small random problem: data columns are sparse-ish positive blobs.
fn random_case(seed: u64, d: usize, n: usize, l: usize) -> (Vec<f64>, State) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut data = vec![0.0; d * n];
    for col in data.chunks_exact_mut(d) {
        for v in col.iter_mut() {
            if rng.random::<f64>() < 0.6 {
                *v = rng.random::<f64>();
            }
        }
        col[rng.random_range(0..d)] += 0.5;
        let s: f64 = col.iter().sum();
        col.iter_mut().for_each(|v| *v /= s);
    }
    let mut r = |k: usize| {
        (0..k)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect::<Vec<f64>>()
    };
    let st = State {
        u: r(d * l),
        bt: r(l * n),
        offsets: r(n),
        means: Vec::new(),
    };
    (data, st)
}

fn fd_check<F: Family>(normalized: bool, seed: u64) {
    let (d, n, l) = (7, 5, 3);
    let (data, st) = random_case(seed, d, n, l);
    let dist = Distributions::new(&data, d).unwrap();
    let p = Problem::new::<F>(dist);
    let s = Sweep {
        l,
        ridge: 1e-2,
        normalized,
    };
    let k = l + usize::from(normalized);
    let h_fd = 1e-5;
    // Column blocks.
    let mut means = vec![0.0; d];
    for j in 0..n {
        let mut x = st.bt[j * l..(j + 1) * l].to_vec();
        x.push(if normalized { st.offsets[j] } else { 0.0 });
        let mut scratch = vec![0.0; d];
        let mut f = |x: &[f64]| column_objective::<F>(&p, &st.u, s, j, x, &mut scratch);
        let f0 = f(&x);
        column_objective::<F>(&p, &st.u, s, j, &x, &mut means);
        let (h, g) = column_system::<F>(&p, &st.u, s, j, &x, &means);
        check_block(&mut f, &x, k, f0, &h, &g, h_fd);
    }
    // Row blocks (offsets fixed).
    let mut rmeans = vec![0.0; n];
    for i in 0..d {
        let x: Vec<f64> = (0..l).map(|a| st.u[a * d + i]).collect();
        let mut scratch = vec![0.0; n];
        let mut f = |x: &[f64]| row_objective::<F>(&p, &st, s, i, x, &mut scratch);
        let f0 = f(&x);
        row_objective::<F>(&p, &st, s, i, &x, &mut rmeans);
        let (h, g) = row_system::<F>(&p, &st, s, i, &x, &rmeans);
        check_block(&mut f, &x, l, f0, &h, &g, h_fd);
    }
}

/// Gradient and Hessian against central differences, the Hessian PSD, and
/// the midpoint inequality along random chords.
fn check_block(
    f: &mut dyn FnMut(&[f64]) -> f64,
    x: &[f64],
    k: usize,
    f0: f64,
    h: &[f64],
    g: &[f64],
    eps: f64,
) {
    let scale = f0.abs().max(1.0);
    for a in 0..k {
        let mut xp = x.to_vec();
        let mut xm = x.to_vec();
        xp[a] += eps;
        xm[a] -= eps;
        let (fp, fm) = (f(&xp), f(&xm));
        let grad = (fp - fm) / (2.0 * eps);
        assert!(
            (grad - g[a]).abs() <= 1e-5 * scale,
            "gradient {a}: fd {grad} vs {}",
            g[a]
        );
        let second = (fp - 2.0 * f0 + fm) / (eps * eps);
        assert!(
            (second - h[a * k + a]).abs() <= 1e-3 * scale,
            "hessian {a}: fd {second} vs {}",
            h[a * k + a]
        );
        for c in 0..k {
            assert!((h[a * k + c] - h[c * k + a]).abs() <= 1e-12 * scale);
        }
    }
    // vᵀ H v ≥ 0 and midpoint convexity for a few directions.
    for t in 0..6 {
        let v: Vec<f64> = (0..x.len())
            .map(|a| {
                if a < k {
                    ((a * 7 + t * 3) % 5) as f64 - 2.0
                } else {
                    0.0
                }
            })
            .collect();
        let vhv: f64 = (0..k)
            .map(|a| (0..k).map(|c| v[a] * h[a * k + c] * v[c]).sum::<f64>())
            .sum();
        assert!(vhv >= -1e-12 * scale);
        let y: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a + 0.7 * b).collect();
        let mid: Vec<f64> = x.iter().zip(&y).map(|(a, b)| 0.5 * (a + b)).collect();
        assert!(f(&mid) <= 0.5 * (f0 + f(&y)) + 1e-12 * scale);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn blocks_are_convex_with_exact_derivatives(seed in 0u64..10_000, normalized in any::<bool>()) {
        fd_check::<Exponential>(normalized, seed);
        fd_check::<Gaussian>(normalized, seed);
    }

    #[test]
    fn penalised_objective_never_rises(seed in 0u64..10_000, l in 1usize..4, normalized in any::<bool>(), gaussian in any::<bool>()) {
        let (d, n) = (12, 9);
        let (data, _) = random_case(seed, d, n, l);
        let dist = Distributions::new(&data, d).unwrap();
        let hist = if gaussian {
            Epca::with_family::<Gaussian>(l).normalized(normalized).seed(seed).max_iterations(40).tolerance(0.0)
                .fit(dist).unwrap().info().objective_history.clone()
        } else {
            Epca::params(l).normalized(normalized).seed(seed).init_scale(1.0).max_iterations(40).tolerance(0.0)
                .fit(dist).unwrap().info().objective_history.clone()
        };
        for w in hist.windows(2) {
            prop_assert!(w[1] <= w[0] + 1e-12 * w[0].abs().max(1.0), "rose from {} to {}", w[0], w[1]);
        }
        prop_assert!(hist.iter().all(|v| v.is_finite() && *v >= -1e-9));
    }
}

#[test]
fn batched_sweep_matches_the_straightforward_one() {
    // d = 1500 crosses a row chunk of the B̃ step.
    for (normalized, d) in [(false, 300), (true, 300), (false, 1500), (true, 1500)] {
        let (n, l) = (37, 3);
        let (data, _) = random_case(5, d, n, l);
        let dist = Distributions::new(&data, d).unwrap();
        let params = Epca::params(l)
            .normalized(normalized)
            .seed(9)
            .max_iterations(15)
            .tolerance(0.0)
            .check()
            .unwrap();
        let mut reports: Vec<IterationReport> = Vec::new();
        let a = params
            .fit_with_observer(dist, |r| reports.push(*r))
            .unwrap();
        let b = params.fit_unbatched(dist, |_| {}).unwrap();
        assert_eq!(reports.len(), 15);
        assert_eq!(
            a.info().objective_history.len(),
            b.info().objective_history.len()
        );
        for (x, y) in a
            .info()
            .objective_history
            .iter()
            .zip(&b.info().objective_history)
        {
            assert!((x - y).abs() <= 1e-8 * x.abs().max(1.0), "{x} vs {y}");
        }
        for (x, y) in a.basis().iter().zip(b.basis()) {
            assert!((x - y).abs() <= 1e-6 * (1.0 + x.abs()), "{x} vs {y}");
        }
    }
}
