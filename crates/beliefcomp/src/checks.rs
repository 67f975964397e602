//! What `solve` checks its results against: the upper bounds on every
//! policy's value at b₀, and the controller's failures.

use anyhow::bail;
use belief_mdp::{ControllerFailures, Evaluation};
use pbvi::BoundsParams;
use pomdp_model::Pomdp;

/// Upper bounds on the optimal value at b₀ (pbvi's bounds module): the
/// fully observed MDP, QMDP and the fast informed bound, V* ≤ FIB ≤ QMDP ≤ MDP.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// Σ_s b₀(s) V_MDP(s).
    pub mdp: f64,
    /// max_a Σ_s b₀(s) Q_MDP(s, a).
    pub qmdp: f64,
    /// The fast informed bound at b₀.
    pub fib: f64,
    /// The fast informed bound's Q(s, a), for `--cap`.
    pub fib_q: pbvi::QFunction,
}

impl Bounds {
    /// The bounds of `model` at its initial belief, or `None` (with a notice
    /// on stderr) when their iterations do not converge.
    pub fn of(model: &Pomdp) -> Option<Self> {
        match pbvi::upper_bounds(model, &BoundsParams::default()) {
            Ok(b) => {
                let b0 = model.initial_belief();
                Some(Self {
                    mdp: b.mdp_value(b0),
                    qmdp: b.qmdp_value(b0),
                    fib: b.fib_value(b0),
                    fib_q: b.fib,
                })
            }
            Err(e) => {
                eprintln!("notice: no upper bounds for this model: {e}");
                None
            }
        }
    }
}

/// Planned and achieved values set against the bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueCheck {
    /// The planned V(b̃₀).
    pub planned: f64,
    /// The tightest upper bound (FIB).
    pub bound: f64,
    /// Whether the plan promises more than any policy can get.
    pub planned_above: bool,
    /// Whether even the lower end of the achieved return's 95% interval is
    /// above the bound (a simulator or filter fault, never a policy's merit).
    pub achieved_above: bool,
}

/// Slack for rounding: relative to the bound's size.
const SLACK: f64 = 1e-6;

impl ValueCheck {
    /// Compares `planned` and the achieved 95% interval `ci95` with the
    /// fast informed bound at b₀, `bound` ([`Bounds::fib`]).
    pub fn new(planned: f64, ci95: (f64, f64), bound: f64) -> Self {
        let tol = SLACK * (1.0 + bound.abs());
        Self {
            planned,
            bound,
            planned_above: planned > bound + tol,
            achieved_above: ci95.0 > bound + tol,
        }
    }

    /// The notices to print, one per problem found.
    pub fn explanations(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.planned_above {
            out.push(format!(
                "warning: the planned V(b0) = {:.4} exceeds the upper bound {:.4} on what any policy \
                 can get (fast informed bound). The compressed belief MDP's transitions are \
                 inconsistent with the model: reconstructions of the successors are more certain \
                 than the successors (too few --bases), or the averager maps them onto support \
                 points far away (too coarse a support: more --samples or --points). The planned \
                 value is not a prediction of the return.",
                self.planned, self.bound
            ));
        }
        if self.achieved_above {
            out.push(format!(
                "warning: the achieved return's 95% interval lies above the upper bound {:.4}: \
                 the simulation and the model disagree (a bug, please report it)",
                self.bound
            ));
        }
        out
    }
}

/// The planned V(b̃₀) set against the achieved return: the check that
/// catches an optimistic plan the bounds cannot (tiger-grid's plan promised
/// 2.56, above Perseus's upper bound 2.52 but below the fast informed bound
/// 2.73, while its controller achieved 1.74 ± 0.33).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanAgreement {
    /// The planned V(b̃₀).
    pub planned: f64,
    /// The achieved return's 95% interval.
    pub ci95: (f64, f64),
}

impl PlanAgreement {
    /// Whether the plan promises more than the upper end of the interval.
    pub fn planned_above(&self) -> bool {
        self.planned > self.ci95.1
    }

    /// Whether the plan promises less than the lower end of the interval.
    pub fn planned_below(&self) -> bool {
        self.planned < self.ci95.0
    }

    /// The notice to print when the plan and the trials disagree.
    pub fn explanation(&self) -> Option<String> {
        let (lo, hi) = self.ci95;
        if self.planned_above() {
            Some(format!(
                "notice: the planned V(b0) = {:.4} lies above the achieved return's 95% interval \
                 [{lo:.4}, {hi:.4}]: the compressed belief MDP is optimistic (its successors take \
                 the values of support beliefs more certain than they are), or the controller \
                 loses what the plan assumed. The planned value is not a prediction of the \
                 return, even when it is below the upper bounds; the achieved return is the result.",
                self.planned
            ))
        } else if self.planned_below() {
            Some(format!(
                "notice: the planned V(b0) = {:.4} lies below the achieved return's 95% interval \
                 [{lo:.4}, {hi:.4}]: the compressed belief MDP is pessimistic and the online \
                 controller (exact beliefs, exact rewards) does better than the plan predicts.",
                self.planned
            ))
        } else {
            None
        }
    }
}

/// Failures the run survived, which a result must admit to.
#[derive(Debug, Clone, PartialEq)]
pub struct Health {
    /// Failed compressions or action evaluations in the controller.
    pub failures: usize,
    /// Steps at which every action failed and action 0 was taken.
    pub fallbacks: usize,
    /// Steps simulated in all.
    pub steps: usize,
    /// The names of the reported quantities that are not finite.
    pub non_finite: Vec<String>,
}

impl Health {
    /// Collects the counts; `named` are reported quantities, `values` the
    /// plan's values at its support points.
    pub fn new(
        failures: usize,
        fallbacks: usize,
        steps: usize,
        named: &[(&str, f64)],
        values: &[f64],
    ) -> Self {
        let mut non_finite: Vec<String> = named
            .iter()
            .filter(|(_, v)| !v.is_finite())
            .map(|(name, _)| name.to_string())
            .collect();
        let bad = values.iter().filter(|v| !v.is_finite()).count();
        if bad > 0 {
            non_finite.push(format!("{bad} support-point values"));
        }
        Self {
            failures,
            fallbacks,
            steps,
            non_finite,
        }
    }

    /// The health of an evaluation of a plan: the controller's `failures`
    /// over the trials' steps, and which of the planned V(b0), the mean and
    /// spread of the returns and the plan's `values` are not finite.
    pub fn of_evaluation(
        eval: &Evaluation,
        failures: ControllerFailures,
        value_initial: f64,
        values: &[f64],
    ) -> Self {
        let steps = eval.trials.iter().map(|t| t.steps).sum();
        Self::new(
            failures.failures,
            failures.fallbacks,
            steps,
            &[
                ("planned V(b0)", value_initial),
                ("mean return", eval.mean),
                ("return standard deviation", eval.std_dev),
            ],
            values,
        )
    }

    /// The share of steps that fell back to action 0.
    pub fn fallback_share(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.fallbacks as f64 / self.steps as f64
        }
    }

    /// Whether anything went wrong.
    pub fn is_clean(&self) -> bool {
        self.failures == 0 && self.fallbacks == 0 && self.non_finite.is_empty()
    }

    /// Says on stderr what went wrong; with `strict`, makes it an error.
    pub fn enforce(&self, strict: bool) -> anyhow::Result<()> {
        if self.is_clean() {
            return Ok(());
        }
        let mut what = Vec::new();
        if self.failures > 0 || self.fallbacks > 0 {
            what.push(format!(
                "the controller failed {} times (compression or lookahead) and fell back to \
                 action 0 at {} of {} steps ({:.2}%)",
                self.failures,
                self.fallbacks,
                self.steps,
                100.0 * self.fallback_share()
            ));
        }
        if !self.non_finite.is_empty() {
            what.push(format!("non-finite values: {}", self.non_finite.join(", ")));
        }
        let message = what.join("; ");
        if strict {
            bail!("--strict: {message}");
        }
        eprintln!("warning: {message}; the evaluation includes these steps (use --strict to fail)");
        Ok(())
    }
}

/// Prints the `evaluation` and `controller` lines that `solve` and
/// `evaluate` share: the achieved return with its 95% interval, then the
/// controller's failures and fallback share.
pub fn print_evaluation(
    eval: &Evaluation,
    horizon: usize,
    seconds: f64,
    controller: impl std::fmt::Debug,
    health: &Health,
) {
    println!(
        "evaluation   mean reward {:.4} ± {:.4} (95% CI [{:.4}, {:.4}]) over {} trials of at most {horizon} steps ({seconds:.2} s)",
        eval.mean,
        (eval.ci95.1 - eval.ci95.0) / 2.0,
        eval.ci95.0,
        eval.ci95.1,
        eval.trials.len()
    );
    println!(
        "controller   {controller:?}: {} failures, {} fallback steps of {} ({:.2}%)",
        health.failures,
        health.fallbacks,
        health.steps,
        100.0 * health.fallback_share()
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fast informed bound at b₀ of the size of Tiger's.
    fn tiger_like() -> f64 {
        24.0
    }

    #[test]
    fn a_plan_above_the_bound_is_detected_and_explained() {
        let c = ValueCheck::new(63.1, (-110.0, -86.0), tiger_like());
        assert!(c.planned_above && !c.achieved_above);
        let text = c.explanations();
        assert_eq!(text.len(), 1);
        assert!(
            text[0].contains("63.1") && text[0].contains("24.0"),
            "{text:?}"
        );
        let ok = ValueCheck::new(19.37, (17.0, 20.0), tiger_like());
        assert!(!ok.planned_above && ok.explanations().is_empty());
        let broken = ValueCheck::new(10.0, (30.0, 40.0), tiger_like());
        assert!(broken.achieved_above);
    }

    #[test]
    fn a_plan_outside_the_achieved_interval_is_reported() {
        let optimistic = PlanAgreement {
            planned: 2.56,
            ci95: (1.41, 2.07),
        };
        assert!(optimistic.planned_above() && !optimistic.planned_below());
        let text = optimistic.explanation().expect("a notice");
        assert!(
            text.contains("2.5600") && text.contains("optimistic"),
            "{text}"
        );
        let pessimistic = PlanAgreement {
            planned: -20.0,
            ci95: (17.0, 20.0),
        };
        assert!(pessimistic.planned_below());
        assert!(pessimistic.explanation().unwrap().contains("pessimistic"));
        let agreed = PlanAgreement {
            planned: 19.37,
            ci95: (17.0, 20.0),
        };
        assert_eq!(agreed.explanation(), None);
    }

    #[test]
    fn failures_are_an_error_only_when_strict() {
        let clean = Health::new(0, 0, 100, &[("v", 1.0)], &[1.0, 2.0]);
        assert!(clean.is_clean() && clean.enforce(true).is_ok());
        let failed = Health::new(3, 2, 100, &[("v", 1.0)], &[1.0]);
        assert!((failed.fallback_share() - 0.02).abs() < 1e-12);
        assert!(failed.enforce(false).is_ok());
        assert!(failed.enforce(true).is_err());
        let nan = Health::new(0, 0, 10, &[("planned V(b0)", f64::NAN)], &[f64::INFINITY]);
        assert_eq!(
            nan.non_finite,
            vec!["planned V(b0)", "1 support-point values"]
        );
        assert!(nan.enforce(true).is_err());
    }
}
