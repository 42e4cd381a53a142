//! The closed-form motion and its derivatives with respect to ln k and ln F0,
//! over many sample times at once: the inner loop of the history fits, where
//! b0 = k/k_per_b0 and A0 = F0/F0_per_A0 are the parameters.
//!
//! With alpha = sqrt(F0/k), omega = sqrt(F0 k)/m, y0 = v0/alpha,
//! theta0 = atan y0, D = y0/(1 + y0^2), theta = omega t and phi = theta0 - theta
//! (Shaw 2012 eqs. 13-14):
//! ```text
//! v = alpha tan(phi)
//! L = (m/k) ln(cos(phi)/cos(theta0)) = (m/k) ln(1 + x),  x = 2 s (y0 c - s)
//! ```
//! where s, c are the sine and cosine of theta/2, so that x, the growth of the
//! logarithm's argument, carries no cancellation at small t. The derivatives:
//! ```text
//! dL/dln k  = -L + (m/2k) (y0 D - tan(phi) (D - theta))
//! dL/dln F0 =      (m/2k) (tan(phi) (D + theta) - y0 D)
//! dv/dln k  = -v/2 + (alpha/2) sec^2(phi) (D - theta)
//! dv/dln F0 =  v/2 - (alpha/2) sec^2(phi) (D + theta)
//! ```
//! and after the stop (theta >= theta0) L = Lf, v = 0 and dv = 0.
//!
//! The loops are branch-free (selects only) with inlined elementary functions
//! ([`crate::numerics::fastmath`]), so they vectorise: 2 lanes with SSE2, 4 with
//! AVX2, chosen at run time. The tests check them against
//! [`super::ClosedFormMotion`] and against central differences.

use super::closed_form::closed_form_stop;
use super::Stop;
use crate::numerics::fastmath::{ln_normal, sin_cos_kernel};

/// The closed-form motion prepared for rows of (t, observation) with
/// derivatives in ln k and ln F0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensitivity {
    alpha: f64,
    omega: f64,
    y0: f64,
    theta0: f64,
    d: f64,
    m_over_k: f64,
    lf: f64,
    tf: f64,
}

/// One row's inverse noise and outputs: residuals (model - y)/sigma and the
/// two Jacobian columns, each scaled by 1/sigma.
pub struct Rows<'a> {
    /// Sample times (s).
    pub t: &'a [f64],
    /// Observations (m or m/s).
    pub y: &'a [f64],
    /// 1/sigma of the observations.
    pub inv_sigma: f64,
    /// Scaled residuals, one per row.
    pub r: &'a mut [f64],
    /// Scaled d(model)/d ln k.
    pub d_ln_k: &'a mut [f64],
    /// Scaled d(model)/d ln F0.
    pub d_ln_f0: &'a mut [f64],
}

impl Sensitivity {
    /// Mass m (kg), impact speed v0 (m/s), F0 (N) and k (kg/m), all finite and
    /// positive; None otherwise (the caller's checked path handles those).
    pub fn new(m: f64, v0: f64, f0: f64, k: f64) -> Option<Self> {
        let finite_positive = |x: f64| x.is_finite() && x > 0.0;
        if !(finite_positive(m) && finite_positive(v0) && finite_positive(f0) && finite_positive(k)) {
            return None;
        }
        let Stop::At { depth, time } = closed_form_stop(m, v0, f0, k) else {
            return None;
        };
        let alpha = (f0 / k).sqrt();
        let y0 = v0 / alpha;
        let d = if y0 < 1e150 { y0 / (1.0 + y0 * y0) } else { 1.0 / y0 };
        let s = Sensitivity {
            alpha,
            omega: f0.sqrt() * k.sqrt() / m,
            y0,
            theta0: y0.atan(),
            d,
            m_over_k: m / k,
            lf: depth,
            tf: time,
        };
        [s.alpha, s.omega, s.y0, s.d, s.m_over_k, s.lf, s.tf]
            .iter()
            .all(|x| x.is_finite())
            .then_some(s)
    }

    /// Lf (m) and its derivatives in ln k and ln F0.
    pub fn final_depth(&self) -> (f64, [f64; 2]) {
        let h = 0.5 * self.m_over_k * self.y0 * self.d;
        (self.lf, [-self.lf + h, -h])
    }

    /// tf (s) and its derivatives in ln k and ln F0.
    pub fn stop_time(&self) -> (f64, [f64; 2]) {
        let h = 0.5 * self.d / self.omega;
        (self.tf, [h - 0.5 * self.tf, -h - 0.5 * self.tf])
    }

    /// Depth rows. Lengths must match (checked).
    pub fn depth_rows(&self, rows: Rows<'_>) {
        dispatch(self, rows, Quantity::Depth);
    }

    /// Velocity rows. Lengths must match (checked).
    pub fn velocity_rows(&self, rows: Rows<'_>) {
        dispatch(self, rows, Quantity::Velocity);
    }

    /// (L, v, dL/dln k, dL/dln F0, dv/dln k, dv/dln F0) at time t.
    #[inline(always)]
    fn lane(&self, t: f64) -> [f64; 6] {
        let wt = self.omega * t;
        let moving = wt < self.theta0;
        let theta = if moving { wt.max(0.0) } else { self.theta0 };
        let (sh, ch) = sin_cos_kernel(0.5 * theta);
        let s = 2.0 * sh * ch;
        let c = (ch - sh) * (ch + sh);
        let x = 2.0 * sh * (self.y0 * ch - sh);
        let g = 1.0 + x;
        let q = 1.0 / g;
        let tan_phi = ((self.y0 * c - s) * q).max(0.0);
        let tan_phi = if moving { tan_phi } else { 0.0 };
        let ln_1p = ln_normal(g) + (x - (g - 1.0)) * q;
        let depth = if moving { self.m_over_k * ln_1p } else { self.lf };
        let v = self.alpha * tan_phi;
        let half_mk = 0.5 * self.m_over_k;
        let y0d = self.y0 * self.d;
        let dl_k = -depth + half_mk * (y0d - tan_phi * (self.d - theta));
        let dl_f = half_mk * (tan_phi * (self.d + theta) - y0d);
        let half_a_sec2 = 0.5 * self.alpha * (1.0 + tan_phi * tan_phi);
        let dv_k = if moving {
            -0.5 * v + half_a_sec2 * (self.d - theta)
        } else {
            0.0
        };
        let dv_f = if moving {
            0.5 * v - half_a_sec2 * (self.d + theta)
        } else {
            0.0
        };
        [depth, v, dl_k, dl_f, dv_k, dv_f]
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Quantity {
    Depth,
    Velocity,
}

fn dispatch(s: &Sensitivity, rows: Rows<'_>, q: Quantity) {
    let n = rows.t.len();
    assert!(
        rows.y.len() == n && rows.r.len() == n && rows.d_ln_k.len() == n && rows.d_ln_f0.len() == n,
        "Sensitivity rows: every slice needs one entry per sample time"
    );
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            unsafe { fill_avx2(s, rows, q) };
            return;
        }
    }
    fill(s, rows, q);
}

#[inline(always)]
fn fill(s: &Sensitivity, rows: Rows<'_>, q: Quantity) {
    let n = rows.t.len();
    let (t, y) = (&rows.t[..n], &rows.y[..n]);
    let (r, jk, jf) = (&mut rows.r[..n], &mut rows.d_ln_k[..n], &mut rows.d_ln_f0[..n]);
    let w = rows.inv_sigma;
    match q {
        Quantity::Depth => {
            for i in 0..n {
                let [l, _, dk, df, _, _] = s.lane(t[i]);
                r[i] = (l - y[i]) * w;
                jk[i] = dk * w;
                jf[i] = df * w;
            }
        }
        Quantity::Velocity => {
            for i in 0..n {
                let [_, v, _, _, dk, df] = s.lane(t[i]);
                r[i] = (v - y[i]) * w;
                jk[i] = dk * w;
                jf[i] = df * w;
            }
        }
    }
}

/// [`fill`] compiled for AVX2.
///
/// # Safety
/// The processor must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fill_avx2(s: &Sensitivity, rows: Rows<'_>, q: Quantity) {
    fill(s, rows, q);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::ClosedFormMotion;

    const M: f64 = 3.6e-3;
    const V0: f64 = 1500.0;
    const F0: f64 = 4.7e4;
    const K: f64 = 0.05;

    fn times(tf: f64, n: usize) -> Vec<f64> {
        // Past the stop as well, and t = 0.
        (0..n).map(|i| 1.2 * tf * i as f64 / (n - 1) as f64).collect()
    }

    fn rows_of(s: &Sensitivity, t: &[f64], q: Quantity) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = t.len();
        let (mut r, mut jk, mut jf) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let y = vec![0.0; n];
        let rows = Rows {
            t,
            y: &y,
            inv_sigma: 1.0,
            r: &mut r,
            d_ln_k: &mut jk,
            d_ln_f0: &mut jf,
        };
        match q {
            Quantity::Depth => s.depth_rows(rows),
            Quantity::Velocity => s.velocity_rows(rows),
        }
        (r, jk, jf)
    }

    #[test]
    fn values_equal_the_closed_form_state() {
        for (v0, f0, k) in [
            (V0, F0, K),
            (1.0, F0, K),
            (5000.0, 1.0, K),
            (300.0, F0, 1e-6),
            (2000.0, 1e7, 10.0),
        ] {
            let s = Sensitivity::new(M, v0, f0, k).unwrap();
            let motion = ClosedFormMotion::new(M, v0, f0, k);
            let t = times(motion.stop().time().unwrap(), 1001);
            let (l, _, _) = rows_of(&s, &t, Quantity::Depth);
            let (v, _, _) = rows_of(&s, &t, Quantity::Velocity);
            let lf = motion.stop().depth().unwrap();
            for (i, &ti) in t.iter().enumerate() {
                let (le, ve) = motion.state(ti);
                assert!((l[i] - le).abs() <= 1e-13 * lf, "v0 {v0} t {ti}: L {} vs {le}", l[i]);
                assert!((v[i] - ve).abs() <= 1e-12 * v0, "v0 {v0} t {ti}: v {} vs {ve}", v[i]);
            }
        }
    }

    #[test]
    fn derivatives_equal_central_differences() {
        let h: f64 = 1e-6;
        let s = Sensitivity::new(M, V0, F0, K).unwrap();
        let t = times(s.tf, 257);
        for q in [Quantity::Depth, Quantity::Velocity] {
            let (_, jk, jf) = rows_of(&s, &t, q);
            let at = |k: f64, f0: f64| rows_of(&Sensitivity::new(M, V0, f0, k).unwrap(), &t, q).0;
            let (kp, km) = (at(K * h.exp(), F0), at(K * (-h).exp(), F0));
            let (fp, fm) = (at(K, F0 * h.exp()), at(K, F0 * (-h).exp()));
            let scale = if q == Quantity::Depth { s.lf } else { V0 };
            for i in 0..t.len() {
                // Skip the kink at the stop itself, where v is not differentiable.
                if (t[i] - s.tf).abs() < 1e-3 * s.tf {
                    continue;
                }
                let (nk, nf) = ((kp[i] - km[i]) / (2.0 * h), (fp[i] - fm[i]) / (2.0 * h));
                assert!((jk[i] - nk).abs() < 1e-7 * scale, "row {i}: d/dln k {} vs {nk}", jk[i]);
                assert!((jf[i] - nf).abs() < 1e-7 * scale, "row {i}: d/dln F0 {} vs {nf}", jf[i]);
            }
        }
        let num = |f: &dyn Fn(&Sensitivity) -> f64| {
            let d = |k: f64, f0: f64| f(&Sensitivity::new(M, V0, f0, k).unwrap());
            [
                (d(K * h.exp(), F0) - d(K * (-h).exp(), F0)) / (2.0 * h),
                (d(K, F0 * h.exp()) - d(K, F0 * (-h).exp())) / (2.0 * h),
            ]
        };
        let (lf, dlf) = s.final_depth();
        let (tf, dtf) = s.stop_time();
        let (nl, nt) = (num(&|s| s.final_depth().0), num(&|s| s.stop_time().0));
        for j in 0..2 {
            assert!((dlf[j] - nl[j]).abs() < 1e-8 * lf, "dLf {j}: {} vs {}", dlf[j], nl[j]);
            assert!((dtf[j] - nt[j]).abs() < 1e-8 * tf, "dtf {j}: {} vs {}", dtf[j], nt[j]);
        }
    }

    #[test]
    fn unusable_inputs_are_refused() {
        assert!(Sensitivity::new(M, V0, 0.0, K).is_none());
        assert!(Sensitivity::new(M, V0, F0, 0.0).is_none());
        assert!(Sensitivity::new(M, f64::NAN, F0, K).is_none());
        assert!(Sensitivity::new(-M, V0, F0, K).is_none());
    }
}
