//! Step control of the implicit flow: the Armijo test on the step size s, and the time step
//! τ, which grows after accepted steps and shrinks after rejected ones.

/// Parameters and state of the step control.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepControl {
    /// Current time step τ.
    pub tau: f64,
    /// Largest τ (τ never grows beyond it).
    pub tau_max: f64,
    /// Smallest τ; a rejection below it stops the flow.
    pub tau_min: f64,
    /// Factor applied to τ after a step accepted with full step size (s = 1).
    pub growth: f64,
    /// Factor applied to τ after a rejected step.
    pub shrink: f64,
    /// Armijo constant σ: accept if `E(x + sΔ) ≤ E(x) + σ·s·(g·Δ)`.
    pub armijo: f64,
    /// Halvings of s tried on one solved direction before the step is rejected.
    pub max_backtracks: usize,
}

impl StepControl {
    /// Step control starting at `tau0`, capped at `tau_max`, with the defaults: growth ×2,
    /// shrink ×¼, σ = 1e-4, three halvings of s, `tau_min = tau0·1e-8`.
    pub fn new(tau0: f64, tau_max: f64) -> Self {
        StepControl {
            tau: tau0.min(tau_max),
            tau_max,
            tau_min: tau0 * 1e-8,
            growth: 2.0,
            shrink: 0.25,
            armijo: 1e-4,
            max_backtracks: 3,
        }
    }

    /// The Armijo test: true when `trial` is finite and at most `current + σ·s·slope`
    /// (`slope = g·Δ < 0`), so an accepted step never raises the energy.
    #[inline]
    pub fn armijo_accepts(&self, current: f64, trial: f64, s: f64, slope: f64) -> bool {
        trial.is_finite() && slope < 0.0 && trial <= current + self.armijo * s * slope
    }

    /// Record an accepted step taken with step size `s`: τ grows (up to `tau_max`) when the
    /// full step was taken, and is scaled by `s` when the line search had to shorten the
    /// step (a shorter τ gives a direction closer to the gradient flow, which suits a
    /// strongly nonlinear stretch better than a long, Newton-like step cut short).
    pub fn accepted(&mut self, s: f64) {
        if s >= 1.0 {
            self.tau = (self.tau * self.growth).min(self.tau_max);
        } else {
            self.tau = (self.tau * s).max(self.tau_min);
        }
    }

    /// Record a rejected step: τ shrinks. Returns false when τ fell below `tau_min`.
    pub fn rejected(&mut self) -> bool {
        self.tau *= self.shrink;
        self.tau >= self.tau_min
    }

    /// The step sizes tried on one direction: 1, ½, ¼, … (`max_backtracks + 1` of them).
    pub fn step_sizes(&self) -> impl Iterator<Item = f64> {
        (0..=self.max_backtracks).map(|k| 0.5f64.powi(k as i32))
    }
}
