//! Fundamental phasors of sampled signals over their last cycle: a least-squares fit of
//! `a cos(wt) + b sin(wt) + c` to the samples of the last `round(1 / (f dt))` steps. Unlike a
//! sliding DFT it is exact for a pure sinusoid whatever the step (60 Hz at 50 us is 333.3 steps
//! per cycle), and the DC term keeps a decaying offset out of the magnitude.

// Small dense matrices read clearer with indices.
#![allow(clippy::needless_range_loop)]

use num_complex::Complex64 as Cplx;
use std::f64::consts::{SQRT_2, TAU};

/// The last cycle of several signals sampled each step.
#[derive(Debug, Clone)]
pub struct CycleWindow {
    channels: usize,
    len: usize,
    w: f64,
    /// Samples, `len` rows of `channels`; row `head` is the newest.
    data: Vec<f64>,
    times: Vec<f64>,
    head: usize,
    filled: usize,
    dt_s: f64,
    fit: Fit,
}

impl CycleWindow {
    /// A window of one cycle at `frequency_hz` for `channels` signals sampled every `dt_s`.
    pub fn new(channels: usize, frequency_hz: f64, dt_s: f64) -> Self {
        let len = ((1.0 / (frequency_hz * dt_s)).round() as usize).max(4);
        Self {
            channels,
            len,
            w: TAU * frequency_hz,
            data: vec![0.0; len * channels],
            times: vec![0.0; len],
            head: len - 1,
            filled: 0,
            dt_s,
            fit: Fit::new(len, TAU * frequency_hz * dt_s),
        }
    }

    /// Add the samples of time `t_s` (one per channel).
    pub fn push(&mut self, t_s: f64, samples: impl IntoIterator<Item = f64>) {
        self.head = (self.head + 1) % self.len;
        self.times[self.head] = t_s;
        let row = &mut self.data[self.head * self.channels..(self.head + 1) * self.channels];
        for (slot, x) in row.iter_mut().zip(samples) {
            *slot = x;
        }
        self.filled = (self.filled + 1).min(self.len);
    }

    /// Fill the window with the last cycle of a sinusoidal steady state ending at t = 0: the
    /// RMS phasors `x` of every channel (a run that starts in steady state has a valid fit
    /// from its first step).
    pub fn fill_steady(&mut self, x: &[Cplx]) {
        let dt = self.dt_s;
        for k in (0..self.len).rev() {
            let t = -(k as f64) * dt;
            let rot = Cplx::from_polar(SQRT_2, self.w * t);
            self.push(t, x.iter().map(|p| (p * rot).re));
        }
    }

    /// Has a whole cycle been seen?
    pub fn full(&self) -> bool {
        self.filled == self.len
    }

    /// The RMS phasors `X` of every channel (`x(t) = sqrt 2 Re{X e^{jwt}}`), into `out`.
    /// Before a whole cycle has been seen, the fit uses what there is. Samples are taken to be
    /// one step apart, so the basis and its normal matrix depend only on the lag: computed once
    /// per fill level and reused.
    ///
    /// Channels are fitted eight at a time in one pass over the rows (eight neighbouring samples
    /// are one cache line), each channel's sums in the order [`CycleWindow::phasor`] takes: the
    /// same bits, without a pass over the whole window per channel.
    pub fn phasors(&self, out: &mut [Cplx]) {
        const CHUNK: usize = 8;
        let n = self.filled;
        let channels = self.channels.min(out.len());
        if n < 3 || n != self.len {
            for (ch, x) in out.iter_mut().enumerate().take(channels) {
                *x = self.phasor(ch);
            }
            return;
        }
        let rotation = self.rotation();
        for first in (0..channels).step_by(CHUNK) {
            let width = CHUNK.min(channels - first);
            let mut rhs = [[0.0; 3]; CHUNK];
            for (k, b) in self.fit.basis.iter().enumerate() {
                let r = if self.head >= k { self.head - k } else { self.head + self.len - k };
                let row = &self.data[r * self.channels + first..r * self.channels + first + width];
                for (acc, &v) in rhs.iter_mut().zip(row) {
                    acc[0] += b[0] * v;
                    acc[1] += b[1] * v;
                    acc[2] += b[2] * v;
                }
            }
            for (x, acc) in out[first..first + width].iter_mut().zip(&rhs) {
                *x = self.fitted(&self.fit, acc, rotation);
            }
        }
    }

    /// `e^{-j w t0}` of the newest sample's time `t0`.
    fn rotation(&self) -> Cplx {
        Cplx::from_polar(1.0, -self.w * self.times[self.head])
    }

    /// The RMS phasor of the fit's sums `rhs` (see [`CycleWindow::phasor`]).
    fn fitted(&self, fit: &Fit, rhs: &[f64; 3], rotation: Cplx) -> Cplx {
        let inv = &fit.inverse;
        let a = inv[0][0] * rhs[0] + inv[0][1] * rhs[1] + inv[0][2] * rhs[2];
        let b = inv[1][0] * rhs[0] + inv[1][1] * rhs[1] + inv[1][2] * rhs[2];
        // a cos(w tau) + b sin(w tau) = sqrt2 Re{X' e^{j w tau}} with X' = (a - jb)/sqrt2,
        // tau = t - t0: X = X' e^{-j w t0}.
        Cplx::new(a, -b) / SQRT_2 * rotation
    }

    /// The RMS phasor of one channel (see [`CycleWindow::phasors`]).
    pub fn phasor(&self, channel: usize) -> Cplx {
        let n = self.filled;
        if n < 3 {
            return Cplx::default();
        }
        // The whole cycle's fit is kept; a partial one (the first cycle only) is made afresh.
        let partial;
        let fit = if n == self.len {
            &self.fit
        } else {
            partial = Fit::new(n, self.w * self.dt_s);
            &partial
        };
        // Lag k is row head - k: tau = -k dt relative to the newest sample.
        let mut rhs = [0.0; 3];
        for (k, b) in fit.basis.iter().enumerate() {
            let r = if self.head >= k { self.head - k } else { self.head + self.len - k };
            let v = self.data[r * self.channels + channel];
            rhs[0] += b[0] * v;
            rhs[1] += b[1] * v;
            rhs[2] += b[2] * v;
        }
        self.fitted(fit, &rhs, self.rotation())
    }
}

/// The least-squares basis `[cos, sin, 1]` at lags `0, -dt, -2dt ...` and its normal matrix's
/// inverse.
#[derive(Debug, Clone)]
struct Fit {
    basis: Vec<[f64; 3]>,
    inverse: [[f64; 3]; 3],
}

impl Fit {
    fn new(samples: usize, w_dt: f64) -> Self {
        let basis: Vec<[f64; 3]> = (0..samples)
            .map(|k| {
                let (s, c) = (-(k as f64) * w_dt).sin_cos();
                [c, s, 1.0]
            })
            .collect();
        let mut m = [[0.0; 3]; 3];
        for b in &basis {
            for i in 0..3 {
                for j in 0..3 {
                    m[i][j] += b[i] * b[j];
                }
            }
        }
        Self { basis, inverse: invert3(m) }
    }
}

fn invert3(m: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    let mut inv = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let (r0, r1) = ((j + 1) % 3, (j + 2) % 3);
            let (c0, c1) = ((i + 1) % 3, (i + 2) % 3);
            inv[i][j] = (m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]) / det;
        }
    }
    inv
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_sinusoid_with_offset_at_a_non_integer_cycle() {
        let (f, dt) = (60.0, 50e-6);
        let mut w = CycleWindow::new(2, f, dt);
        let x = Cplx::from_polar(1000.0, 0.7);
        for k in 0..2000 {
            let t = k as f64 * dt;
            let v = SQRT_2 * (x * Cplx::from_polar(1.0, TAU * f * t)).re;
            w.push(t, [v + 50.0, -v]);
        }
        let mut out = [Cplx::default(); 2];
        w.phasors(&mut out);
        assert!((out[0] - x).norm() < 1e-9 * x.norm(), "{}", out[0]);
        assert!((out[1] + x).norm() < 1e-9 * x.norm(), "{}", out[1]);
    }
}
