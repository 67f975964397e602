//! A solved plan on disk (`solve --save-plan`), and its evaluation
//! (`beliefcomp evaluate FILE --plan PLAN`).

use std::path::Path;

use anyhow::{Context, bail};
use belief_mdp::{BeliefDistance, BeliefKnn, SupportAverager};
use epca::{EpcaModel, Exponential, PcaModel};
use fvi::{GridAverager, GridMode, KnnAverager, KnnWeighting};
use serde::{Deserialize, Serialize};

/// The file's first field, so that another JSON file is refused by name.
pub const FORMAT: &str = "beliefcomp-plan";
/// Bumped whenever the layout changes.
pub const VERSION: u32 = 1;

/// How the support points are averaged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum SavedAverager {
    /// A regular grid (its nodes follow from the box and the counts).
    Grid {
        /// Lowest coordinate per axis.
        lower: Vec<f64>,
        /// Highest coordinate per axis.
        upper: Vec<f64>,
        /// Nodes per axis.
        counts: Vec<usize>,
        /// Weighting.
        mode: GridMode,
    },
    /// k nearest neighbours between coordinates.
    Knn {
        /// The support points.
        points: Vec<Vec<f64>>,
        /// Neighbours.
        k: usize,
    },
    /// k nearest neighbours between reconstructed beliefs.
    Belief {
        /// The support points.
        points: Vec<Vec<f64>>,
        /// Neighbours.
        k: usize,
        /// Whether the distance is the cross-entropy (`--metric kl`) rather
        /// than Euclidean (absent in older plans: Euclidean).
        #[serde(default)]
        cross_entropy: bool,
    },
}

/// Everything `evaluate` needs to act as `solve`'s controller did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SavedPlan {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`].
    pub version: u32,
    /// `epca`, `epcaunnormalised`, `pca` or `none`.
    pub compressor: String,
    /// The compressor as saved by epca (empty for `none`).
    pub compressor_bytes: Vec<u8>,
    /// |S| of the model planned for (after `--episodic`).
    pub states: usize,
    /// Whether resets were turned into an absorbing end (`--episodic`).
    pub episodic: bool,
    /// The averager over the support points.
    pub averager: SavedAverager,
    /// V at the support points.
    pub values: Vec<f64>,
    /// V(b̃₀) as planned.
    pub value_initial: f64,
    /// Whether the controller caps posterior values by the fast informed
    /// bound (`--cap`; absent in older plans: no).
    #[serde(default)]
    pub cap: bool,
    /// Whether the capped values follow the residual rule (`--cap-rule
    /// residual`; absent in older plans: no).
    #[serde(default)]
    pub residual: bool,
}

/// A compressor read back from a plan.
pub enum LoadedCompressor {
    /// E-PCA (either link).
    Epca(EpcaModel<Exponential>),
    /// PCA.
    Pca(PcaModel),
    /// No compression.
    None(belief_mdp::IdentityCompressor),
}

impl SavedAverager {
    /// The saved form of `averager`.
    pub fn of(averager: &SupportAverager) -> Self {
        match averager {
            SupportAverager::Grid(g) => Self::Grid {
                lower: g.lower(),
                upper: g.upper(),
                counts: g.counts(),
                mode: g.mode(),
            },
            SupportAverager::Knn(k) => Self::Knn {
                points: averager.points(),
                k: k.k(),
            },
            SupportAverager::Belief(b) => Self::Belief {
                points: averager.points(),
                k: b.k(),
                cross_entropy: b.distance() == BeliefDistance::CrossEntropy,
            },
        }
    }

    /// The averager again (`compressor` reconstructs for the belief metric).
    pub fn rebuild<C: epca::Compressor + Clone + 'static>(
        &self,
        compressor: &C,
    ) -> anyhow::Result<SupportAverager> {
        Ok(match self {
            Self::Grid {
                lower,
                upper,
                counts,
                mode,
            } => SupportAverager::Grid(GridAverager::new(lower, upper, counts, *mode)?),
            Self::Knn { points, k } => {
                SupportAverager::Knn(KnnAverager::new(points, *k, KnnWeighting::Uniform)?)
            }
            Self::Belief {
                points,
                k,
                cross_entropy,
            } => {
                let distance = if *cross_entropy {
                    BeliefDistance::CrossEntropy
                } else {
                    BeliefDistance::Euclidean
                };
                SupportAverager::Belief(
                    BeliefKnn::new(compressor, points.clone(), *k)?.with_distance(distance),
                )
            }
        })
    }
}

impl SavedPlan {
    /// Writes the plan as JSON.
    pub fn save(&self, path: &Path) -> anyhow::Result<()> {
        let text = serde_json::to_string(self)?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
    }

    /// Reads a plan written by [`SavedPlan::save`].
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text =
            std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
        let plan: Self = serde_json::from_slice(&text)
            .with_context(|| format!("{} is not a beliefcomp plan", path.display()))?;
        if plan.format != FORMAT || plan.version != VERSION {
            bail!(
                "{} is a {} file of version {}, not a {FORMAT} file of version {VERSION}",
                path.display(),
                plan.format,
                plan.version
            );
        }
        Ok(plan)
    }

    /// The compressor stored in the plan.
    pub fn compressor(&self) -> anyhow::Result<LoadedCompressor> {
        let bytes = self.compressor_bytes.as_slice();
        Ok(match self.compressor.as_str() {
            "epca" | "epcaunnormalised" => LoadedCompressor::Epca(EpcaModel::load(bytes)?),
            "pca" => LoadedCompressor::Pca(PcaModel::load(bytes)?),
            "none" => LoadedCompressor::None(belief_mdp::IdentityCompressor::new(self.states)?),
            other => bail!("unknown compressor {other:?} in the plan"),
        })
    }
}

/// A compressor that can be written into a plan.
pub trait SaveCompressor {
    /// The compressor's bytes as its crate saves them (empty for `none`).
    fn to_bytes(&self) -> anyhow::Result<Vec<u8>>;
}

impl SaveCompressor for EpcaModel<Exponential> {
    fn to_bytes(&self) -> anyhow::Result<Vec<u8>> {
        let mut out = Vec::new();
        self.save(&mut out)?;
        Ok(out)
    }
}

impl SaveCompressor for PcaModel {
    fn to_bytes(&self) -> anyhow::Result<Vec<u8>> {
        let mut out = Vec::new();
        self.save(&mut out)?;
        Ok(out)
    }
}

impl SaveCompressor for belief_mdp::IdentityCompressor {
    fn to_bytes(&self) -> anyhow::Result<Vec<u8>> {
        Ok(Vec::new())
    }
}
