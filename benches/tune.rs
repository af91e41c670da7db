//! The thesis-sized genetic algorithm (target: 2000 fitness evaluations on the full nonlinear
//! chapter-3 fault window in under 5 minutes on a 2-core machine): params/tune/
//! ch3_it2_fault.yaml as it is (population 20, 100 generations: 2020 evaluations), and the
//! same GA on the linearized model (ch3_it2_linear.yaml). Prints wall times and ISE.
//!
//! Run: `cargo bench --bench tune`.

use std::path::Path;
use t2grid::tune::{tune, TuneConfig};

fn main() {
    for file in ["params/tune/ch3_it2_fault.yaml", "params/tune/ch3_it2_linear.yaml"] {
        let config = TuneConfig::load(Path::new(file)).unwrap();
        let before = config.ise(&config.start()).unwrap();
        let start = std::time::Instant::now();
        let r = tune(&config, |_| {}).unwrap();
        let wall = start.elapsed().as_secs_f64();
        let evaluations = r.history.last().map_or(0, |h| h.evaluations);
        println!(
            "{file}: {evaluations} evaluations in {wall:.1} s wall on {} threads ({:.1} ms each), ISE {before:.6} -> {:.6}",
            rayon::current_num_threads(),
            wall / evaluations as f64 * 1e3,
            r.best_fitness
        );
    }
}
