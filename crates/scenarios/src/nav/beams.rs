//! Range beams read from an occupancy map (Fox, Burgard & Thrun 1999's
//! proximity sensing, discretised): the distance along a compass direction
//! to the first cell that is not free, binned, with noise of one bin.

use serde::{Deserialize, Serialize};

use crate::ScenarioError;
use crate::maps::OccupancyMap;

/// A direction on the grid: one of the 8 compass steps `(dx, dy)`.
pub type Step = (i64, i64);

/// The four axis directions, east, north, west, south (counter-clockwise).
pub const AXES: [Step; 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];

/// The step rotated a quarter turn counter-clockwise (to the robot's left).
pub fn left_of((dx, dy): Step) -> Step {
    (-dy, dx)
}

/// The distance in metres from the centre of cell (x, y) along `step` to
/// the near face of the first cell that is not free (unknown and
/// off-map cells block like walls), capped at `max_range`. A cell that is
/// itself not free reads 0.
pub fn beam_range(map: &OccupancyMap, x: usize, y: usize, step: Step, max_range: f64) -> f64 {
    let (x, y) = (x as i64, y as i64);
    if !map.is_free(x, y) || step == (0, 0) {
        return 0.0;
    }
    let cell_length = map.resolution() * ((step.0 * step.0 + step.1 * step.1) as f64).sqrt();
    let mut free = 0i64;
    loop {
        let half_plus = (free as f64 + 0.5) * cell_length;
        if half_plus >= max_range {
            return max_range;
        }
        let (nx, ny) = (x + (free + 1) * step.0, y + (free + 1) * step.1);
        if !map.is_free(nx, ny) {
            return half_plus;
        }
        free += 1;
    }
}

/// How readings are binned and how noisy they are.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamParams {
    /// Readings are capped here (metres); the last bin means "at least this far".
    pub max_range: f64,
    /// Width of a reading bin (metres).
    pub bin: f64,
    /// Probability that a beam reports its true bin; the rest is split
    /// evenly between the two neighbouring bins (folded back at the ends).
    pub hit_probability: f64,
}

impl BeamParams {
    /// Checks the values; the error names the field.
    pub fn check(&self, prefix: &str) -> Result<(), ScenarioError> {
        if !(self.bin.is_finite() && self.bin > 0.0) {
            return Err(ScenarioError::Config(format!(
                "{prefix}.bin = {} must be a positive number of metres",
                self.bin
            )));
        }
        if !(self.max_range.is_finite() && self.max_range >= self.bin) {
            return Err(ScenarioError::Config(format!(
                "{prefix}.max_range = {} must be at least one bin ({})",
                self.max_range, self.bin
            )));
        }
        if self.bins() > 1024 {
            return Err(ScenarioError::Config(format!(
                "{prefix}: max_range / bin gives {} bins; at most 1024",
                self.bins()
            )));
        }
        if !(self.hit_probability > 0.0 && self.hit_probability <= 1.0) {
            return Err(ScenarioError::Config(format!(
                "{prefix}.hit_probability = {} must lie in (0, 1]",
                self.hit_probability
            )));
        }
        Ok(())
    }

    /// Number of reading values per beam: ⌈max_range / bin⌉ + 1.
    pub fn bins(&self) -> usize {
        ((self.max_range / self.bin - 1e-9).ceil() as usize) + 1
    }

    /// The bin of a range in metres.
    pub fn bin_of(&self, range: f64) -> usize {
        (((range / self.bin) + 1e-9).floor() as usize).min(self.bins() - 1)
    }

    /// P(reported bin | true bin) as sparse `(bin, p)`, summing to 1.
    pub fn reading_distribution(&self, true_bin: usize) -> Vec<(usize, f64)> {
        let n = self.bins();
        let miss = (1.0 - self.hit_probability) / 2.0;
        let mut p = vec![(true_bin, self.hit_probability)];
        for neighbour in [
            true_bin.checked_sub(1),
            Some(true_bin + 1).filter(|&b| b < n),
        ] {
            match neighbour {
                Some(b) if miss > 0.0 => p.push((b, miss)),
                Some(_) => {}
                None => p[0].1 += miss,
            }
        }
        p.retain(|&(_, q)| q > 0.0);
        p
    }
}

/// The sparse joint distribution of independent beams, beam k with
/// parameters `beams[k].0` and true bin `beams[k].1`: observation
/// `Σ_k bin_k · Π_{j<k} bins_j` (mixed radix, first beam fastest).
pub fn joint_distribution(beams: &[(BeamParams, usize)]) -> Vec<(usize, f64)> {
    let mut joint = vec![(0usize, 1.0f64)];
    let mut radix = 1usize;
    for (params, b) in beams {
        let single = params.reading_distribution(*b);
        joint = joint
            .iter()
            .flat_map(|&(z, p)| single.iter().map(move |&(k, q)| (z + k * radix, p * q)))
            .collect();
        radix *= params.bins();
    }
    joint.sort_unstable_by_key(|&(z, _)| z);
    joint
}

/// Number of joint observations, `Π bins_k` (`None` on overflow).
pub fn joint_observations(beams: &[BeamParams]) -> Option<usize> {
    beams
        .iter()
        .try_fold(1usize, |n, b| n.checked_mul(b.bins()))
}

/// The observation names: one reading per beam, e.g. `r2-0-3-1`.
pub fn observation_names(beams: &[BeamParams]) -> Vec<String> {
    let total = joint_observations(beams).unwrap_or(0);
    (0..total)
        .map(|mut z| {
            let digits: Vec<String> = beams
                .iter()
                .map(|b| {
                    let d = z % b.bins();
                    z /= b.bins();
                    d.to_string()
                })
                .collect();
            format!("r{}", digits.join("-"))
        })
        .collect()
}
