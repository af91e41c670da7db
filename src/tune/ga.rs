//! A real-coded genetic algorithm with the operators and defaults of MATLAB's `ga`, which the
//! thesis used (THESIS.md §3.6, Table 3.2): uniform creation within the bounds, rank fitness
//! scaling (`1/sqrt(rank)`), stochastic uniform selection, elites carried over, scattered
//! crossover for a `crossover_fraction` of the rest, Gaussian mutation (scale 1, shrink 1:
//! the standard deviation starts at the bounds' width and shrinks linearly to 0 over the run)
//! for the others, clamped to the bounds; subpopulations with forward migration (the best
//! `migration_fraction` of subpopulation n replace the worst of n + 1 every
//! `migration_interval` generations).
//!
//! Why not a crate: the GA crates on crates.io (genevo, oxigen ...) each lack some of these
//! operators or the subpopulations, and the point is to run what the thesis ran. Fitness
//! evaluations of a generation run in parallel (rayon); the random draws are all made on one
//! thread from one seeded ChaCha stream, so a seed gives the same run on any number of cores.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use thiserror::Error;

/// Settings of a run (defaults: THESIS.md Table 3.2, MATLAB's defaults where it is silent).
#[derive(Debug, Clone, PartialEq)]
pub struct GaSettings {
    /// Individuals over all subpopulations (20).
    pub population: usize,
    /// Subpopulations, of equal size (2: migration needs two).
    pub subpopulations: usize,
    /// Generations (100).
    pub generations: usize,
    /// Elites per subpopulation, carried over unchanged (2).
    pub elite: usize,
    /// Share of the non-elite children made by crossover (0.8); the rest by mutation.
    pub crossover_fraction: f64,
    /// Generations between migrations (20).
    pub migration_interval: usize,
    /// Share of a subpopulation that migrates (0.2).
    pub migration_fraction: f64,
    /// Seed of the random stream.
    pub seed: u64,
}

impl Default for GaSettings {
    fn default() -> Self {
        Self {
            population: 20,
            subpopulations: 2,
            generations: 100,
            elite: 2,
            crossover_fraction: 0.8,
            migration_interval: 20,
            migration_fraction: 0.2,
            seed: 1,
        }
    }
}

/// A setting that makes no run.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("genetic algorithm: {0}")]
pub struct GaError(pub String);

/// One generation's figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenerationStats {
    /// Generation (0: the initial population).
    pub generation: usize,
    /// Best fitness so far.
    pub best: f64,
    /// Mean fitness of the generation (finite values only).
    pub mean: f64,
    /// Fitness evaluations so far.
    pub evaluations: usize,
}

/// The result of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct GaResult {
    /// The best individual found.
    pub best: Vec<f64>,
    /// Its fitness.
    pub best_fitness: f64,
    /// Every generation's figures.
    pub history: Vec<GenerationStats>,
}

/// Fitness of a failed evaluation (a diverging simulation): worse than any real one, finite so
/// that ranking stays a total order.
pub const WORST_FITNESS: f64 = 1e300;

impl GaSettings {
    fn check(&self, genes: usize) -> Result<(), GaError> {
        let e = |m: String| Err(GaError(m));
        if genes == 0 {
            return e("no genes".into());
        }
        if self.subpopulations == 0 || !self.population.is_multiple_of(self.subpopulations) {
            return e(format!(
                "population {} does not split into {} equal subpopulations",
                self.population, self.subpopulations
            ));
        }
        let size = self.population / self.subpopulations;
        if size < 2 || self.elite >= size {
            return e(format!(
                "subpopulations of {size} need at least 2 individuals and more than elite = {}",
                self.elite
            ));
        }
        if !(0.0..=1.0).contains(&self.crossover_fraction) || !(0.0..=1.0).contains(&self.migration_fraction) {
            return e("crossover_fraction and migration_fraction must be in [0, 1]".into());
        }
        if self.generations == 0 {
            return e("generations must be at least 1".into());
        }
        Ok(())
    }
}

/// Minimize `fitness` over the box `bounds` (`(lower, upper)` per gene). `progress` sees every
/// generation. A NaN fitness counts as [`WORST_FITNESS`].
pub fn minimize<F>(
    fitness: F,
    bounds: &[(f64, f64)],
    s: &GaSettings,
    progress: impl FnMut(&GenerationStats),
) -> Result<GaResult, GaError>
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    minimize_from(fitness, bounds, None, s, progress)
}

/// [`minimize`] with `start` as the first individual of the initial population (MATLAB's
/// InitialPopulationMatrix), so that the result is never worse than the starting point.
pub fn minimize_from<F>(
    fitness: F,
    bounds: &[(f64, f64)],
    start: Option<&[f64]>,
    s: &GaSettings,
    mut progress: impl FnMut(&GenerationStats),
) -> Result<GaResult, GaError>
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    s.check(bounds.len())?;
    if let Some((i, b)) = bounds.iter().enumerate().find(|(_, b)| !(b.0.is_finite() && b.1.is_finite() && b.0 <= b.1)) {
        return Err(GaError(format!("gene {i}: bounds {b:?} are not a finite interval")));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let size = s.population / s.subpopulations;
    let evaluate = |pop: &[Vec<f64>]| -> Vec<f64> {
        pop.par_iter()
            .map(|x| fitness(x))
            .map(|f| if f.is_nan() { WORST_FITNESS } else { f.min(WORST_FITNESS) })
            .collect()
    };
    let uniform =
        |rng: &mut ChaCha8Rng| -> Vec<f64> { bounds.iter().map(|&(lo, hi)| rng.gen_range(lo..=hi)).collect() };
    let mut subpops: Vec<Vec<Vec<f64>>> =
        (0..s.subpopulations).map(|_| (0..size).map(|_| uniform(&mut rng)).collect()).collect();
    if let Some(x) = start {
        if x.len() != bounds.len() {
            return Err(GaError(format!("start has {} genes, the bounds {}", x.len(), bounds.len())));
        }
        subpops[0][0] = x.iter().zip(bounds).map(|(v, &(lo, hi))| v.clamp(lo, hi)).collect();
    }
    let mut scores: Vec<Vec<f64>> = subpops.iter().map(|p| evaluate(p)).collect();
    let mut evaluations = s.population;
    let mut history = Vec::with_capacity(s.generations + 1);
    let (mut best, mut best_fitness) = (subpops[0][0].clone(), f64::INFINITY);
    let mut record = |generation: usize, subpops: &[Vec<Vec<f64>>], scores: &[Vec<f64>], evaluations: usize| {
        for (p, sc) in subpops.iter().zip(scores) {
            for (x, f) in p.iter().zip(sc) {
                if *f < best_fitness {
                    best_fitness = *f;
                    best = x.clone();
                }
            }
        }
        let finite: Vec<f64> = scores.iter().flatten().copied().filter(|f| *f < WORST_FITNESS).collect();
        let mean = if finite.is_empty() { f64::NAN } else { finite.iter().sum::<f64>() / finite.len() as f64 };
        let st = GenerationStats { generation, best: best_fitness, mean, evaluations };
        progress(&st);
        st
    };
    history.push(record(0, &subpops, &scores, evaluations));
    let n_xover = ((s.crossover_fraction * (size - s.elite) as f64).round() as usize).min(size - s.elite);
    let n_mut = size - s.elite - n_xover;
    for generation in 1..=s.generations {
        // Gaussian mutation's spread: the bounds' width, shrinking linearly to 0 at the end.
        let shrink = 1.0 - (generation - 1) as f64 / s.generations as f64;
        let mut children_all = Vec::with_capacity(s.subpopulations);
        for (pop, sc) in subpops.iter().zip(&scores) {
            let order = ranking(sc);
            let mut children: Vec<Vec<f64>> = order.iter().take(s.elite).map(|&i| pop[i].clone()).collect();
            let parents = stochastic_uniform(&order, 2 * n_xover + n_mut, &mut rng);
            for k in 0..n_xover {
                let (a, b) = (&pop[parents[2 * k]], &pop[parents[2 * k + 1]]);
                children.push(a.iter().zip(b).map(|(x, y)| if rng.gen_bool(0.5) { *x } else { *y }).collect());
            }
            for k in 0..n_mut {
                let p = &pop[parents[2 * n_xover + k]];
                children.push(
                    p.iter()
                        .zip(bounds)
                        .map(|(x, &(lo, hi))| {
                            let z: f64 = rng.sample(StandardNormal);
                            (x + z * (hi - lo) * shrink).clamp(lo, hi)
                        })
                        .collect(),
                );
            }
            children_all.push(children);
        }
        subpops = children_all;
        scores = subpops.iter().map(|p| evaluate(p)).collect();
        evaluations += s.population;
        if s.subpopulations > 1 && generation.is_multiple_of(s.migration_interval.max(1)) {
            migrate_forward(&mut subpops, &mut scores, s.migration_fraction);
        }
        history.push(record(generation, &subpops, &scores, evaluations));
    }
    Ok(GaResult { best, best_fitness, history })
}

/// Indices from best (lowest fitness) to worst; ties by index, so the order is deterministic.
fn ranking(scores: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&a, &b| scores[a].total_cmp(&scores[b]).then(a.cmp(&b)));
    order
}

/// MATLAB's `fitscalingrank` then `selectionstochunif`: expectations `1/sqrt(rank)` scaled to
/// sum to `n`, laid on a line and sampled at `n` equally spaced points from a random start.
fn stochastic_uniform(order: &[usize], n: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let raw: Vec<f64> = (1..=order.len()).map(|r| 1.0 / (r as f64).sqrt()).collect();
    let total: f64 = raw.iter().sum();
    let step = total / n.max(1) as f64;
    let mut position = rng.gen_range(0.0..step);
    let (mut cumulative, mut k) = (raw[0], 0);
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        while position > cumulative && k + 1 < raw.len() {
            k += 1;
            cumulative += raw[k];
        }
        out.push(order[k]);
        position += step;
    }
    // Pair parents in random order (MATLAB shuffles the selection).
    for i in (1..out.len()).rev() {
        let j = rng.gen_range(0..=i);
        out.swap(i, j);
    }
    out
}

/// The best `fraction` of each subpopulation replaces the worst of the next one.
fn migrate_forward(subpops: &mut [Vec<Vec<f64>>], scores: &mut [Vec<f64>], fraction: f64) {
    let size = subpops[0].len();
    let n = ((fraction * size as f64).round() as usize).min(size);
    let migrants: Vec<Vec<(Vec<f64>, f64)>> = subpops
        .iter()
        .zip(scores.iter())
        .map(|(p, sc)| ranking(sc).into_iter().take(n).map(|i| (p[i].clone(), sc[i])).collect())
        .collect();
    for to in 1..subpops.len() {
        let worst: Vec<usize> = ranking(&scores[to]).into_iter().rev().take(n).collect();
        for ((x, f), w) in migrants[to - 1].iter().zip(worst) {
            subpops[to][w] = x.clone();
            scores[to][w] = *f;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_settings_are_named() {
        let s = GaSettings { population: 21, ..GaSettings::default() };
        let e = minimize(|x| x[0], &[(0.0, 1.0)], &s, |_| {}).unwrap_err();
        assert!(e.0.contains("equal subpopulations"), "{e}");
        let e = minimize(|x| x[0], &[(1.0, 0.0)], &GaSettings::default(), |_| {}).unwrap_err();
        assert!(e.0.contains("bounds"), "{e}");
    }

    #[test]
    fn selection_favours_the_best_ranks() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let order: Vec<usize> = (0..10).collect();
        let mut count = [0usize; 10];
        for _ in 0..200 {
            for i in stochastic_uniform(&order, 10, &mut rng) {
                count[i] += 1;
            }
        }
        assert!(count[0] > count[4] && count[4] > count[9], "{count:?}");
    }
}
