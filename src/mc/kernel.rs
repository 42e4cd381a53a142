//! The Monte Carlo hot loop over columns: one chunk's samples are drawn into
//! arrays (one per input), and Lf and tf are computed over them in loops
//! without branches, which the compiler vectorises (AVX2 when the processor has
//! it, chosen at run time; the same IEEE operations per lane, so the numbers do
//! not depend on it).
//!
//! The loops cover the common case only: every input finite and inside the
//! model's domain, F0 > 0, k > 0 and 1e-4 <= x = k v0^2/F0 < 1e15. Anything else
//! (no strength, no inertia, a draw outside the domain, huge or tiny x) comes out
//! as NaN, and the caller evaluates that sample on the checked scalar path,
//! which handles every limit exactly as `predict` does.
//!
//! ```text
//! F0 = (pi/4) D0^2 kA A0 Y0,   k = (pi/4) D0^2 kB rho_t b0
//! Lf = m/(2k) ln(1 + x),       tf = m atan(sqrt x) / sqrt(k F0)
//! ```

use crate::cavity::A0Law;
use crate::numerics::fastmath;

/// Per-sample strength force F0 (N) and inertia per unit b0, (pi/4) D0^2 kB rho_t
/// (kg/m), for one chunk; NaN where the common path does not apply.
#[derive(Default)]
pub(super) struct Forces {
    pub f0: Vec<f64>,
    pub inv_f0: Vec<f64>,
    pub k_per_b0: Vec<f64>,
}

/// The columns of one chunk that do not depend on the grid speed.
pub(super) struct Columns<'a> {
    pub mass: &'a [f64],
    pub diameter: &'a [f64],
    pub density: &'a [f64],
    pub youngs_modulus: &'a [f64],
    pub poisson_ratio: &'a [f64],
    pub yield_stress: &'a [f64],
    pub ka: &'a [f64],
    pub kb: &'a [f64],
    /// When E and nu are fixed and Y0 is lognormal: ln(Y0/median) per sample
    /// (sigma z, from the draws), E, nu and the median. A0's logarithm is then
    /// ln(E c/((1 - c nu) median)), taken once, less sigma z: no logarithm or
    /// division per sample, and no cancellation between two large logarithms.
    pub ln_yield: Option<(&'a [f64], f64, f64, f64)>,
}

/// A0 = offset + scale ln(e c_e / ((1 - c_nu nu) y)) (Bishop: 2/3, 2/3, 1/3, 1;
/// Tate: 2/3, 1, 2/3, 0), or a given value: loop invariants, so the loop body
/// has no branch on the law.
#[derive(Clone, Copy)]
struct A0Form {
    given: Option<f64>,
    offset: f64,
    scale: f64,
    c_e: f64,
    c_nu: f64,
}

impl A0Form {
    fn of(law: A0Law) -> Self {
        let (given, offset, scale, c_e, c_nu) = match law {
            A0Law::Given(v) => (Some(v), 0.0, 0.0, 0.0, 0.0),
            A0Law::Bishop => (None, 2.0 / 3.0, 2.0 / 3.0, 1.0 / 3.0, 1.0),
            A0Law::Tate => (None, 2.0 / 3.0, 1.0, 2.0 / 3.0, 0.0),
        };
        A0Form {
            given,
            offset,
            scale,
            c_e,
            c_nu,
        }
    }
}

/// A0 in the common case: finite, >= 0, from a ratio that is a normal number;
/// NaN otherwise.
#[inline(always)]
fn a0_common(form: &A0Form, e: f64, nu: f64, y: f64) -> f64 {
    let ratio = e * form.c_e / ((1.0 - form.c_nu * nu) * y);
    let normal = (f64::MIN_POSITIVE..f64::INFINITY).contains(&ratio);
    let ln = fastmath::ln_normal(if normal { ratio } else { 1.0 });
    let a0 = form.offset + form.scale * ln;
    if normal & (a0 >= 0.0) {
        a0
    } else {
        f64::NAN
    }
}

#[inline(always)]
fn positive_normal(x: f64) -> bool {
    (f64::MIN_POSITIVE..f64::INFINITY).contains(&x)
}

#[inline(always)]
fn forces_loop(law: A0Law, c: &Columns, out: &mut Forces) {
    let form = A0Form::of(law);
    match (form.given, c.ln_yield) {
        (Some(_), _) => forces_body::<true, false>(&form, c, out),
        (None, Some(_)) => forces_body::<false, true>(&form, c, out),
        (None, None) => forces_body::<false, false>(&form, c, out),
    }
}

/// The loop of [`forces_loop`]; `GIVEN` takes A0 as the given constant, `LOGS`
/// takes A0's logarithm from the ln Y0 column (E and nu fixed).
#[inline(always)]
fn forces_body<const GIVEN: bool, const LOGS: bool>(form: &A0Form, c: &Columns, out: &mut Forces) {
    let n = c.mass.len();
    let (f0, inv_f0, kpb) = (&mut out.f0[..n], &mut out.inv_f0[..n], &mut out.k_per_b0[..n]);
    let (d, rho, e, nu, y, ka, kb, m) = (
        &c.diameter[..n],
        &c.density[..n],
        &c.youngs_modulus[..n],
        &c.poisson_ratio[..n],
        &c.yield_stress[..n],
        &c.ka[..n],
        &c.kb[..n],
        &c.mass[..n],
    );
    let given = form.given.unwrap_or(0.0);
    let (ln_y, ln_elastic) = match c.ln_yield {
        Some((l, e, nu, median)) if LOGS => (&l[..n], (e * form.c_e / ((1.0 - form.c_nu * nu) * median)).ln()),
        _ => (&c.yield_stress[..n], 0.0),
    };
    for i in 0..n {
        let a0 = if GIVEN {
            given
        } else if LOGS {
            // The ratio E c/((1 - c nu) Y0) must be a normal number, as in
            // `a0_common`: its logarithm between those of the extremes.
            let ln = ln_elastic - ln_y[i];
            let a0 = form.offset + form.scale * ln;
            if (-708.0..709.0).contains(&ln) & (a0 >= 0.0) {
                a0
            } else {
                f64::NAN
            }
        } else {
            a0_common(form, e[i], nu[i], y[i])
        };
        let area = std::f64::consts::FRAC_PI_4 * d[i] * d[i];
        let f = area * ka[i] * a0 * y[i];
        let k = area * kb[i] * rho[i];
        // The domain of the model (as the scalar path checks it); NaN and
        // infinity fail these comparisons. `&` rather than `&&`: no branches.
        let ok = positive_normal(m[i])
            & (d[i] > 0.0)
            & (rho[i] > 0.0)
            & positive_normal(e[i])
            & (nu[i] > -1.0)
            & (nu[i] < 0.5)
            & positive_normal(y[i])
            & (ka[i] >= 0.0)
            & (kb[i] > 0.0)
            & positive_normal(f)
            & positive_normal(k);
        f0[i] = if ok { f } else { f64::NAN };
        inv_f0[i] = 1.0 / f0[i];
        kpb[i] = if ok { k } else { f64::NAN };
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn forces_avx2(law: A0Law, c: &Columns, out: &mut Forces) {
    forces_loop(law, c, out);
}

/// Fills `out` (resized to the chunk) with F0 and k/b0 per sample.
pub(super) fn forces(law: A0Law, c: &Columns, out: &mut Forces) {
    let n = c.mass.len();
    out.f0.resize(n, 0.0);
    out.k_per_b0.resize(n, 0.0);
    out.inv_f0.resize(n, 0.0);
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            unsafe { forces_avx2(law, c, out) };
            return;
        }
    }
    forces_loop(law, c, out);
}

#[inline(always)]
fn stops_loop(mass: &[f64], f: &Forces, b0: &[f64], v0: &[f64], depth: &mut [f64], time: &mut [f64]) {
    let n = mass.len();
    let (m, f0, inv_f0, kpb, b0, v0) = (
        &mass[..n],
        &f.f0[..n],
        &f.inv_f0[..n],
        &f.k_per_b0[..n],
        &b0[..n],
        &v0[..n],
    );
    let (depth, time) = (&mut depth[..n], &mut time[..n]);
    for i in 0..n {
        // Three divisions per sample (two in ln and atan, one shared by Lf and
        // tf) and one square root: with s = sqrt(k F0) and y = v0 s/F0 = sqrt x,
        // Lf = m s ln(1 + x) / (2 k s) and tf = m k atan(y) / (k s).
        let k = kpb[i] * b0[i];
        let x = k * v0[i] * v0[i] * inv_f0[i];
        let kf = k * f0[i];
        let ok = (1e-4..1e15).contains(&x) & (v0[i] > 0.0) & positive_normal(k) & positive_normal(kf);
        let (xs, ks, kfs, vs) = if ok { (x, k, kf, v0[i]) } else { (1.0, 1.0, 1.0, 1.0) };
        let s = kfs.sqrt();
        let y = vs * s * inv_f0[i];
        let u = 1.0 + xs;
        // ln(1 + x) = ln u + (x - (u - 1))/u; the correction is below an ulp of
        // ln u, so a single-precision reciprocal of u is ample for it.
        let ln1p = fastmath::ln_normal(u) + (xs - (u - 1.0)) * f64::from(1.0 / (u as f32));
        let r = m[i] / (ks * s);
        let lf = 0.5 * ln1p * s * r;
        let tf = fastmath::atan_nonneg(if ok { y } else { 1.0 }) * ks * r;
        depth[i] = if ok { lf } else { f64::NAN };
        time[i] = if ok { tf } else { f64::NAN };
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn stops_avx2(mass: &[f64], f: &Forces, b0: &[f64], v0: &[f64], depth: &mut [f64], time: &mut [f64]) {
    stops_loop(mass, f, b0, v0, depth, time);
}

/// Lf (m) and tf (s) per sample from F0, k/b0, b0 and v0; NaN where the common
/// path does not apply (the caller then takes the checked scalar path).
///
/// # Panics
/// If `depth` or `time` is not as long as `mass`.
pub(super) fn stops(mass: &[f64], f: &Forces, b0: &[f64], v0: &[f64], depth: &mut [f64], time: &mut [f64]) {
    assert!(
        depth.len() == mass.len() && time.len() == mass.len(),
        "one Lf and one tf per sample"
    );
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            unsafe { stops_avx2(mass, f, b0, v0, depth, time) };
            return;
        }
    }
    stops_loop(mass, f, b0, v0, depth, time);
}

#[inline(always)]
fn scaled_exp_loop(scale: f64, x: &mut [f64]) {
    for v in x.iter_mut() {
        let moderate = v.abs() <= 708.0;
        let e = fastmath::exp_moderate(if moderate { *v } else { 0.0 });
        *v = if moderate { scale * e } else { f64::NAN };
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn scaled_exp_avx2(scale: f64, x: &mut [f64]) {
    scaled_exp_loop(scale, x);
}

/// x <- scale e^x in place (the lognormal's second step).
pub(super) fn scaled_exp(scale: f64, x: &mut [f64]) {
    let orig: Vec<usize> = x
        .iter()
        .enumerate()
        .filter(|(_, v)| v.abs() > 708.0)
        .map(|(i, _)| i)
        .collect();
    let big: Vec<f64> = orig.iter().map(|&i| x[i]).collect();
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            unsafe { scaled_exp_avx2(scale, x) };
        } else {
            scaled_exp_loop(scale, x);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    scaled_exp_loop(scale, x);
    for (&i, &v) in orig.iter().zip(&big) {
        x[i] = scale * v.exp();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::{closed_form_stop, Stop};

    #[test]
    fn the_lognormal_exponential_matches_the_standard_library() {
        let mut x: Vec<f64> = (0..2000).map(|i| (i as f64 - 1000.0) * 0.75).collect();
        let want: Vec<f64> = x.iter().map(|v| 2.0 * v.exp()).collect();
        scaled_exp(2.0, &mut x);
        for (a, b) in x.iter().zip(&want) {
            assert!(a == b || ((a - b) / b).abs() < 5e-16, "{a:e} vs {b:e}");
        }
    }

    #[test]
    fn the_columns_equal_the_scalar_closed_form() {
        // A spread of physical and awkward values: the common path must agree
        // with the checked closed form to a few ulp, and mark the rest NaN.
        let n = 64;
        let mass: Vec<f64> = (0..n).map(|i| 1e-3 * (1.0 + i as f64)).collect();
        let d = vec![6.4e-3; n];
        let rho = vec![2710.0; n];
        let e = vec![68.9e9; n];
        let nu = vec![0.33; n];
        let y: Vec<f64> = (0..n)
            .map(|i| if i == 5 { 0.0 } else { 1e8 * (1.0 + i as f64) })
            .collect();
        let ka = vec![1.0; n];
        let kb = vec![1.0; n];
        let c = Columns {
            mass: &mass,
            diameter: &d,
            density: &rho,
            youngs_modulus: &e,
            poisson_ratio: &nu,
            yield_stress: &y,
            ka: &ka,
            kb: &kb,
            ln_yield: None,
        };
        let mut f = Forces {
            f0: vec![],
            inv_f0: vec![],
            k_per_b0: vec![],
        };
        forces(A0Law::Bishop, &c, &mut f);
        let b0: Vec<f64> = (0..n)
            .map(|i| if i == 7 { 0.0 } else { 0.5 + 0.01 * i as f64 })
            .collect();
        let v0: Vec<f64> = (0..n)
            .map(|i| if i == 9 { 0.0 } else { 10.0 * (1.0 + i as f64).powi(2) })
            .collect();
        let (mut lf, mut tf) = (vec![0.0; n], vec![0.0; n]);
        stops(&mass, &f, &b0, &v0, &mut lf, &mut tf);
        for i in 0..n {
            if [5, 7, 9].contains(&i) {
                assert!(
                    lf[i].is_nan() && tf[i].is_nan(),
                    "sample {i} must take the checked path"
                );
                continue;
            }
            let a0 = A0Law::Bishop.a0_from(e[i], nu[i], y[i]).unwrap().unwrap();
            let area = std::f64::consts::PI * d[i] * d[i] / 4.0;
            let Stop::At { depth, time } = closed_form_stop(mass[i], v0[i], area * a0 * y[i], area * rho[i] * b0[i])
            else {
                panic!("stops")
            };
            assert!((lf[i] / depth - 1.0).abs() < 1e-14, "Lf at {i}: {} vs {depth}", lf[i]);
            assert!((tf[i] / time - 1.0).abs() < 1e-14, "tf at {i}: {} vs {time}", tf[i]);
        }
    }
}
