//! Per-stage wall-clock counters of the step loop, compiled in with `--features profiling`
//! (without it `timed!` is the bare expression: no cost). Per thread; `take()` reads and resets.
//!
//! `cargo bench --bench plant --features profiling` prints the breakdown of a `smib` run.

/// The stages of one simulation step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Components stamping the right-hand side (sources, machine EMF, histories).
    Stamp,
    /// The network solve.
    Solve,
    /// Components updating their history and states from the solution (machine flux, branches).
    PostStep,
    /// The plant's own control and mechanics around the network (PLL, converters, turbine, DC link).
    PlantControls,
    /// The controller under test.
    Controller,
}

/// Accumulated seconds per stage.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageTimes {
    /// Right-hand side stamping [s].
    pub stamp_s: f64,
    /// Network solve [s].
    pub solve_s: f64,
    /// Post-step updates [s].
    pub post_step_s: f64,
    /// Plant controls and mechanics [s].
    pub plant_controls_s: f64,
    /// Controller [s].
    pub controller_s: f64,
}

#[cfg(feature = "profiling")]
thread_local! {
    static TIMES: std::cell::Cell<StageTimes> = std::cell::Cell::new(StageTimes::default());
}

/// Add `seconds` to `stage` (only with the `profiling` feature).
#[cfg(feature = "profiling")]
pub fn add(stage: Stage, seconds: f64) {
    TIMES.with(|t| {
        let mut v = t.get();
        match stage {
            Stage::Stamp => v.stamp_s += seconds,
            Stage::Solve => v.solve_s += seconds,
            Stage::PostStep => v.post_step_s += seconds,
            Stage::PlantControls => v.plant_controls_s += seconds,
            Stage::Controller => v.controller_s += seconds,
        }
        t.set(v);
    });
}

/// The accumulated times of this thread, reset to zero (all zero without the feature).
pub fn take() -> StageTimes {
    #[cfg(feature = "profiling")]
    {
        TIMES.with(|t| t.replace(StageTimes::default()))
    }
    #[cfg(not(feature = "profiling"))]
    {
        StageTimes::default()
    }
}

/// Time `$e` into `$stage` with the `profiling` feature; just `$e` without it.
#[macro_export]
macro_rules! timed {
    ($stage:expr, $e:expr) => {{
        #[cfg(feature = "profiling")]
        let start = std::time::Instant::now();
        let value = $e;
        #[cfg(feature = "profiling")]
        $crate::profiling::add($stage, start.elapsed().as_secs_f64());
        value
    }};
}
