//! When the controller takes its samples, in plant steps. A control period that is a whole
//! number of steps samples every so many steps, as the RTDS and its board did in chapter 3. A
//! period that is not (the thesis's chapters 4 and 5: the plant at 55 us, the board at 50 us,
//! each on its own clock) is a board behind analog I/O: sample m is taken at `m T_c`, from the
//! newest plant output - that of the plant step whose interval `[t_k, t_k + dt)` holds `m T_c` -
//! and its command holds until the next one is applied. Instants are kept in integer
//! nanoseconds, so that coincidences (`11 x 50 us = 10 x 55 us`) fall on the step exactly.

/// The sampling schedule of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Sampling {
    /// One sample every `steps` plant steps; `step_in_period` counts to it.
    Every { steps: u64, step_in_period: u64 },
    /// The board's own clock: the next sample's number and both periods [ns].
    Asynchronous { next: u64, period_ns: u64, step_ns: u64 },
}

/// Nanoseconds of `s` seconds, when that is a whole number of them.
fn whole_ns(s: f64) -> Option<u64> {
    let ns = s * 1e9;
    (ns >= 1.0 && (ns - ns.round()).abs() < 1e-6 * ns.max(1.0)).then(|| ns.round() as u64)
}

impl Sampling {
    /// The schedule of a control period `period_s` on plant steps of `step_s`; `None` when the
    /// period is not a whole number of steps and either is not a whole number of nanoseconds.
    pub(crate) fn new(period_s: f64, step_s: f64) -> Option<Self> {
        let n = period_s / step_s;
        if n >= 1.0 - 1e-9 && (n - n.round()).abs() < 1e-6 {
            return Some(Self::Every { steps: n.round() as u64, step_in_period: 0 });
        }
        Some(Self::Asynchronous { next: 0, period_ns: whole_ns(period_s)?, step_ns: whole_ns(step_s)? })
    }

    /// Samples that fall in plant step `k` (the schedule is at step `k`).
    #[inline]
    pub(crate) fn samples(&self, k: u64) -> u64 {
        match *self {
            Self::Every { step_in_period, .. } => u64::from(step_in_period == 0),
            Self::Asynchronous { next, period_ns, step_ns } => {
                // Samples m >= next with m T_c < (k + 1) dt.
                let end_ns = (k + 1) * step_ns;
                end_ns.div_ceil(period_ns).saturating_sub(next)
            }
        }
    }

    /// Past plant step `k`, whose samples have been taken.
    #[inline]
    pub(crate) fn advance(&mut self, k: u64) {
        match self {
            Self::Every { steps, step_in_period } => {
                *step_in_period += 1;
                if step_in_period == steps {
                    *step_in_period = 0;
                }
            }
            Self::Asynchronous { next, period_ns, step_ns } => *next = ((k + 1) * *step_ns).div_ceil(*period_ns),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The thesis's rig: the board's sample m at 50 m us lands in the 55 us plant step
    /// `floor(50 m / 55)` - closed form - and nowhere else.
    #[test]
    fn a_50_us_board_on_a_55_us_plant_samples_in_the_step_that_holds_each_instant() {
        let mut s = Sampling::new(50e-6, 55e-6).unwrap();
        assert!(matches!(s, Sampling::Asynchronous { .. }));
        let mut taken = Vec::new();
        for k in 0..1100u64 {
            for _ in 0..s.samples(k) {
                taken.push(k);
            }
            s.advance(k);
        }
        let expected: Vec<u64> = (0..).map(|m: u64| 50 * m / 55).take_while(|&k| k < 1100).collect();
        assert_eq!(taken, expected);
        // 11 samples in every 10 steps; one step in ten holds two.
        assert_eq!(taken.len(), 1210);
    }

    #[test]
    fn a_period_of_whole_steps_samples_every_so_many_steps() {
        let mut s = Sampling::new(100e-6, 50e-6).unwrap();
        let taken: Vec<u64> = (0..10)
            .filter(|&k| {
                let n = s.samples(k);
                s.advance(k);
                n == 1
            })
            .collect();
        assert_eq!(taken, [0, 2, 4, 6, 8]);
        assert_eq!(Sampling::new(1e-4 / 3.0, 50e-6), None, "not a whole number of nanoseconds");
    }
}
