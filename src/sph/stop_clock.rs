//! When a shot will stop: the estimate behind `sph run`'s progress bar and ETA.
//!
//! A shot ends when the projectile stops, long before the run's time limit
//! (ten crossings of the target at the impact speed), so a bar that counted
//! the time against the limit would stall at a few percent. The bar's
//! fraction is instead the time reached over an estimated stop time. The
//! estimate is the rigid projectile's own law of motion with b0 held at its
//! current value (docs/physics.md, motion): dv/dt = -(alpha + beta v^2). alpha is
//! the quasi-static deceleration kA A0 Y0 pi R^2 / m, fixed by the target and
//! the nose; beta is read off the SPH deceleration as the run goes,
//! beta = (a - alpha)/v^2, smoothed over the last few samples. From speed v the
//! closed form stops the projectile after atan(v sqrt(beta/alpha)) /
//! sqrt(alpha beta), which tends to v/alpha as beta -> 0.
//!
//! It is an estimate for a progress bar, not a result: b0 rises as the
//! projectile slows (Shaw's quartic), so early in a fast shot it runs short.

/// The estimated stop time of a running shot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopClock {
    /// The quasi-static deceleration kA A0 Y0 pi R^2 / m (m/s^2); 0 if the
    /// target has no strength term, and then the projectile never stops.
    alpha: f64,
    /// The smoothed dynamic coefficient beta (1/m), once a sample gave one.
    beta: Option<f64>,
    /// The run's time limit (s): no estimate goes past it.
    limit: f64,
}

/// The weight of a new sample in beta's running mean: about the last five
/// samples (fifty steps of a shot) count.
const SMOOTHING: f64 = 0.2;

impl StopClock {
    /// A clock for a shot whose quasi-static deceleration is `alpha` (m/s^2,
    /// 0 or not finite for none) and whose run stops at `limit` (s; a limit
    /// that is NaN or not positive counts as none, infinity).
    pub fn new(alpha: f64, limit: f64) -> Self {
        StopClock {
            alpha: if alpha.is_finite() && alpha > 0.0 { alpha } else { 0.0 },
            beta: None,
            limit: if limit > 0.0 { limit } else { f64::INFINITY },
        }
    }

    /// The estimated stop time (s) after a sample at time `t` (s), with the
    /// projectile at speed `v` (m/s, positive into the target) and decelerating
    /// at `a` (m/s^2). Never before `t` and never after the limit: `t` once the
    /// projectile has stopped (v <= 0), the limit if nothing will stop it (no
    /// strength term). A deceleration that is not finite leaves beta as it was.
    pub fn update(&mut self, t: f64, v: f64, a: f64) -> f64 {
        if v <= 0.0 || !v.is_finite() {
            return t.min(self.limit);
        }
        if self.alpha == 0.0 {
            return self.limit.max(t);
        }
        // (f64::max would take a NaN for 0, so the finite test comes first.)
        let sample = if a.is_finite() {
            (a - self.alpha).max(0.0) / (v * v)
        } else {
            f64::NAN
        };
        if sample.is_finite() {
            self.beta = Some(match self.beta {
                None => sample,
                Some(old) => old + SMOOTHING * (sample - old),
            });
        }
        let beta = self.beta.unwrap_or(0.0);
        // atan(x)/x, 1 at x = 0.
        let x = v * (beta / self.alpha).sqrt();
        let shrink = if x < 1e-8 { 1.0 } else { x.atan() / x };
        (t + v / self.alpha * shrink).clamp(t.min(self.limit), self.limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rigid law dv/dt = -(alpha + beta v^2) stepped by RK4 from v0 until
    /// it stops: (the samples (t, v, a) every `every` steps, the stop time).
    fn trajectory(alpha: f64, beta: f64, v0: f64, dt: f64, every: usize) -> (Vec<(f64, f64, f64)>, f64) {
        let f = |v: f64| -(alpha + beta * v * v);
        let (mut t, mut v) = (0.0, v0);
        let mut samples = vec![];
        let mut n = 0;
        loop {
            let k1 = f(v);
            let k2 = f(v + 0.5 * dt * k1);
            let k3 = f(v + 0.5 * dt * k2);
            let k4 = f(v + dt * k3);
            let next = v + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            if next <= 0.0 {
                // Within the last step: the deceleration is nearly alpha there.
                return (samples, t + v / (alpha + beta * v * v));
            }
            v = next;
            t += dt;
            n += 1;
            if n % every == 0 {
                samples.push((t, v, alpha + beta * v * v));
            }
        }
    }

    #[test]
    fn on_the_rigid_law_it_predicts_the_stop_time_from_every_sample() {
        // Shaw's flat 3.6 g, 6.4 mm projectile into aluminium-1 at 2.5 km/s:
        // alpha = A0 Y0 pi R^2/m = 1.4535 GPa x 8.936e-3 m^2/kg, and beta =
        // b0 rho pi R^2/m with b0 = 0.6 (kB = 1 for a flat nose).
        let area_per_mass = std::f64::consts::PI * 3.2e-3 * 3.2e-3 / 3.6e-3;
        let alpha = 1.4535e9 * area_per_mass;
        let beta = 0.6 * 2710.0 * area_per_mass;
        let (samples, stop) = trajectory(alpha, beta, 2500.0, 1e-9, 1000);
        // atan(v0 sqrt(beta/alpha))/sqrt(alpha beta) = atan(2.644)/13,738 per s =
        // 88.0 us; the SPH shot stops at 72 us, as b0 rises while it slows.
        assert!((stop / 88.02e-6 - 1.0).abs() < 1e-3, "{stop}");
        let mut clock = StopClock::new(alpha, 1e-3);
        for (t, v, a) in samples {
            let estimate = clock.update(t, v, a);
            assert!((estimate - stop).abs() < 1e-9, "at {t} s: {estimate} against {stop}");
        }
    }

    #[test]
    fn a_noisy_deceleration_is_smoothed_and_the_estimate_stays_between_now_and_the_limit() {
        let (alpha, beta) = (1.3e7, 14.5);
        let (samples, stop) = trajectory(alpha, beta, 2000.0, 1e-8, 100);
        let mut clock = StopClock::new(alpha, 500e-6);
        let mut worst: f64 = 0.0;
        for (i, (t, v, a)) in samples.iter().enumerate() {
            // +-50% alternating noise, as a contact's step-to-step force has.
            let noisy = a * if i % 2 == 0 { 1.5 } else { 0.5 };
            let estimate = clock.update(*t, *v, noisy);
            assert!(estimate >= *t && estimate <= 500e-6, "{estimate} at {t}");
            if i > 10 {
                worst = worst.max((estimate - stop).abs() / stop);
            }
        }
        assert!(worst < 0.1, "worst error {worst}");
        // A spike that is not finite is ignored; one that is huge only pulls
        // the estimate toward now.
        let before = clock;
        let kept = clock.beta.unwrap();
        let mut nan = before;
        let ignored = nan.update(1e-6, 1000.0, f64::NAN);
        assert_eq!(nan, before, "a NaN deceleration leaves beta as it was");
        let mut same = before;
        let expected = same.update(1e-6, 1000.0, alpha + kept * 1e6);
        assert!((ignored - expected).abs() < 1e-15, "{ignored} against {expected}");
        let mut spiked = before;
        let e = spiked.update(1e-6, 1000.0, 1e300);
        assert!(e.is_finite() && e >= 1e-6, "{e}");
    }

    #[test]
    fn the_limits_no_strength_a_stopped_projectile_and_the_time_limit() {
        // No strength term: nothing stops the projectile, so the run's limit.
        assert_eq!(StopClock::new(0.0, 4e-4).update(1e-5, 800.0, 1e8), 4e-4);
        assert_eq!(StopClock::new(f64::NAN, 4e-4).update(1e-5, 800.0, 1e8), 4e-4);
        // Stopped (or rebounding): now.
        assert_eq!(StopClock::new(1e7, 4e-4).update(3e-5, 0.0, 1e7), 3e-5);
        assert_eq!(StopClock::new(1e7, 4e-4).update(3e-5, -1.0, 1e7), 3e-5);
        // No dynamic term: v/alpha, the constant deceleration's stop.
        let e = StopClock::new(1e7, 1.0).update(0.0, 100.0, 1e7);
        assert!((e - 1e-5).abs() < 1e-18, "{e}");
        // A slow strength and a short limit: the limit.
        assert_eq!(StopClock::new(1.0, 4e-4).update(1e-5, 800.0, 1.0), 4e-4);
        // Past the limit: the limit, never more.
        assert_eq!(StopClock::new(1e7, 4e-4).update(5e-4, 800.0, 1e7), 4e-4);
        // No limit (NaN or not positive): the estimate alone, and no panic
        // (clamp would panic on a NaN bound); a speed that is not a number
        // counts as stopped.
        for limit in [f64::NAN, 0.0, -1.0] {
            let e = StopClock::new(1e7, limit).update(0.0, 100.0, 1e7);
            assert!((e - 1e-5).abs() < 1e-18, "{e}");
            assert_eq!(StopClock::new(0.0, limit).update(1e-5, 800.0, 1e8), f64::INFINITY);
        }
        assert_eq!(StopClock::new(1e7, 4e-4).update(1e-5, f64::NAN, 1e7), 1e-5);
    }
}
