//! Inlinable, branch-free elementary functions for the hot loops (Monte Carlo,
//! fitting, the prepared Lf).
//!
//! The standard library's `ln`, `sin`, `atan` are calls into the C library:
//! accurate, but opaque to the compiler, so a loop over samples pays a call per
//! element and is never vectorised. These are the fdlibm algorithms (Sun
//! Microsystems, 1993; the same coefficients as musl's `log`, `__sin`, `__cos`
//! and `atan`) with their range reductions written as selects instead of
//! branches. Each is within 1 ulp of the correctly rounded result on its
//! stated domain in fdlibm's analysis; the tests below check 2 ulp against the
//! C library over millions of arguments.
//!
//! Domains are preconditions, not checks, because a check is a branch:
//! - [`ln_normal`]: positive, normal, finite x;
//! - [`ln_above_1_5`]: finite x >= 1.5;
//! - [`ln_1p`]: x >= 0 and finite (1 + x normal);
//! - [`sin_cos_kernel`]: |x| <= pi/4;
//! - [`atan_nonneg`]: 0 <= x < 2^66 (beyond, atan is pi/2 to the last bit);
//! - [`exp_moderate`]: |x| <= 708.
//!
//! Callers outside these domains use the standard library.

use super::ln_table::LN_TABLE;

const LN2_HI: f64 = f64::from_bits(0x3FE6_2E42_FEE0_0000);
const LN2_LO: f64 = f64::from_bits(0x3DEA_39EF_3579_3C76);
const LG1: f64 = f64::from_bits(0x3FE5_5555_5555_5593);
const LG2: f64 = f64::from_bits(0x3FD9_9999_9997_FA04);
const LG3: f64 = f64::from_bits(0x3FD2_4924_9422_9359);
const LG4: f64 = f64::from_bits(0x3FCC_71C5_1D8E_78AF);
const LG5: f64 = f64::from_bits(0x3FC7_4664_96CB_03DE);
const LG6: f64 = f64::from_bits(0x3FC3_9A09_D078_C69F);
const LG7: f64 = f64::from_bits(0x3FC2_F112_DF3E_5244);

/// 2^52 as f64: adding it to a small integer's bits converts without `cvtqq2pd`,
/// which AVX2 lacks.
const TWO52: f64 = 4_503_599_627_370_496.0;

/// x = m 2^k with m in [sqrt(2)/2, sqrt(2)): (k, m - 1), exact.
#[inline(always)]
fn reduce(x: f64) -> (f64, f64) {
    let bits = x.to_bits().wrapping_add((0x3FF0_0000 - 0x3FE6_A09E) << 32);
    // k + 1023 sits in bits 52..63 after the shift; convert it through 2^52.
    let k = f64::from_bits((bits >> 52) | TWO52.to_bits()) - (TWO52 + 1023.0);
    let m = f64::from_bits((bits & 0x000F_FFFF_FFFF_FFFF) + (0x3FE6_A09E << 32));
    (k, m - 1.0)
}

/// ln x for positive, normal, finite x (fdlibm `e_log.c`).
#[inline(always)]
pub fn ln_normal(x: f64) -> f64 {
    let (k, f) = reduce(x);
    log_tail(k, f, f / (2.0 + f))
}

/// The rest of fdlibm's logarithm from k, f = m - 1 and s = f/(2 + f).
#[inline(always)]
fn log_tail(k: f64, f: f64, s: f64) -> f64 {
    let hfsq = 0.5 * f * f;
    let z = s * s;
    let w = z * z;
    let t1 = w * (LG2 + w * (LG4 + w * LG6));
    let t2 = z * (LG1 + w * (LG3 + w * (LG5 + w * LG7)));
    let r = t2 + t1;
    s * (hfsq + r) + k * LN2_LO - hfsq + f + k * LN2_HI
}

/// The table logarithms' reduction: x = 2^k z with z in [0.6875, 1.375), and
/// where z's table row starts in the flattened table (4 i for row i). k is
/// left an integer, in [-1023, 1024]: each caller converts it the way its code
/// runs fastest.
#[inline(always)]
fn table_reduce(x: f64) -> (i64, f64, usize) {
    const OFF: u64 = 0x3FE6_0000_0000_0000;
    let bits = x.to_bits();
    let tmp = bits.wrapping_sub(OFF);
    // Row i = bits 45..52 of tmp; 4 i taken as one shift and one mask.
    let j = ((tmp >> 43) & (127 << 2)) as usize;
    let k = (tmp as i64) >> 52;
    let z = f64::from_bits(bits.wrapping_sub(tmp & (0xFFF << 52)));
    (k, z, j)
}

/// Row j/4 of [`LN_TABLE`] from [`table_reduce`]'s j.
#[inline(always)]
fn table_row(j: usize) -> [f64; 4] {
    let flat = LN_TABLE.as_flattened();
    [flat[j], flat[j + 1], flat[j + 2], flat[j + 3]]
}

/// ln x for normal, finite x >= 1.5, without a division: the scheme of ARM's
/// optimized-routines `log` (Szabolcs Nagy, 2018) without FMA. x = 2^k z with
/// z in [0.6875, 1.375); a 128-entry table gives c near z with ln c, and
/// r = (z - c)/c is exact to about an ulp because c is stored as a
/// double-double. Then ln x = k ln 2 + ln c + ln(1 + r), |r| < 1/256, the last
/// by its Taylor series to r^7 (omitted terms below 1e-19). Near x = 1 the
/// table's ln c and r cancel, hence the domain; there use [`ln_normal`].
#[inline(always)]
pub fn ln_above_1_5(x: f64) -> f64 {
    let (k, z, j) = table_reduce(x);
    // Shifted to a small positive integer and converted through 2^52: AVX2 has
    // no vector conversion from 64-bit integers, and callers' loops vectorise it.
    let k = f64::from_bits(((k + 1024) as u64) | TWO52.to_bits()) - (TWO52 + 1024.0);
    let [invc, logc, chi, clo] = table_row(j);
    // z and chi lie in one binade interval, so z - chi is exact (Sterbenz).
    let r = ((z - chi) - clo) * invc;
    let w = k * LN2_HI + logc;
    let hi = w + r;
    let lo = (w - hi) + r + k * LN2_LO;
    // ln(1 + r) - r in Estrin's form: 20 cycles of latency instead of 28.
    let r2 = r * r;
    let r4 = r2 * r2;
    let p = (r2 * (-0.5 + r * (1.0 / 3.0)) + r4 * (-0.25 + r * 0.2)) + (r4 * r2) * (-1.0 / 6.0 + r * (1.0 / 7.0));
    (lo + p) + hi
}

/// [`ln_above_1_5`] with fused multiply-adds: the reduction is ARM's FMA form,
/// r = z/c - 1 = fma(z, 1/c, -1) with one rounding (the table's 1/c is exact
/// as stored, c being defined as its reciprocal), and the polynomial fuses too.
/// Fewer instructions and a shorter dependency chain; call it only from code
/// compiled with the `fma` target feature, where `mul_add` is one instruction
/// (elsewhere it is a library call: correct, but slow).
#[inline(always)]
pub fn ln_above_1_5_fma(x: f64) -> f64 {
    let (k, z, j) = table_reduce(x);
    // Scalar code: one `cvtsi2sd` instead of the vector loops' 2^52 trick
    // (four integer instructions, a move and a subtraction).
    let k = k as f64;
    let [invc, logc, _, _] = table_row(j);
    let r = z.mul_add(invc, -1.0);
    let w = k.mul_add(LN2_HI, logc);
    let hi = w + r;
    // hi's rounding error plus k ln2's low part, the addition that waits for
    // hi last, so that lo is ready before the polynomial is.
    let lo = (w - hi) + k.mul_add(LN2_LO, r);
    // ln(1 + r) - r to r^6: |r| < 1/256 and ln x > 0.4 here, so the omitted
    // r^7/7 is below 5e-18 relative (0.04 ulp). lo, 1e-16 of hi at most,
    // joins the polynomial's fused steps instead of taking an addition of its own.
    let r2 = r * r;
    let r4 = r2 * r2;
    let q = r2.mul_add(-1.0 / 6.0, r.mul_add(0.2, -0.25));
    let p = r2.mul_add(r.mul_add(1.0 / 3.0, -0.5), r4.mul_add(q, lo));
    p + hi
}

/// ln x for any x: [`ln_normal`] on its domain, the standard library elsewhere
/// (zero, subnormals, negatives, infinities and NaN).
#[inline(always)]
pub fn ln(x: f64) -> f64 {
    if (f64::MIN_POSITIVE..f64::INFINITY).contains(&x) {
        ln_normal(x)
    } else {
        ln_special(x)
    }
}

#[cold]
#[inline(never)]
fn ln_special(x: f64) -> f64 {
    x.ln()
}

/// ln(1 + x) for finite x >= 0, accurate in relative terms down to x = 0:
/// with u = 1 + x rounded, ln(1 + x) = ln u + (x - (u - 1))/u to first order
/// in the rounding error of u (Goldberg 1991, theorem 4's companion).
#[inline(always)]
pub fn ln_1p(x: f64) -> f64 {
    let u = 1.0 + x;
    ln_normal(u) + (x - (u - 1.0)) / u
}

/// [`ln_1p`] when 1/(1 + x) is already known (it saves the division).
#[inline(always)]
pub fn ln_1p_with_inverse(x: f64, u: f64, inv_u: f64) -> f64 {
    ln_normal(u) + (x - (u - 1.0)) * inv_u
}

const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549);
const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6);
const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5);
const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D);
const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB);
const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C);
const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C);
const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177);
const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590);
const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD);
const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4);
const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4);

/// sin and cos of |r| <= pi/4 (fdlibm `k_sin.c`, `k_cos.c` with no tail).
#[inline(always)]
pub fn sin_cos_kernel(r: f64) -> (f64, f64) {
    let z = r * r;
    let w = z * z;
    let rs = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let sin = r + z * r * (S1 + z * rs);
    let rc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    let cos = one_minus + (((1.0 - one_minus) - hz) + z * rc);
    (sin, cos)
}

const AT: [f64; 11] = [
    f64::from_bits(0x3FD5_5555_5555_550D),
    f64::from_bits(0xBFC9_9999_9998_EBC4),
    f64::from_bits(0x3FC2_4924_9200_83FF),
    f64::from_bits(0xBFBC_71C6_FE23_1671),
    f64::from_bits(0x3FB7_45CD_C54C_206E),
    f64::from_bits(0xBFB3_B0F2_AF74_9A6D),
    f64::from_bits(0x3FB1_0D66_A0D0_3D51),
    f64::from_bits(0xBFAD_DE2D_52DE_FD9A),
    f64::from_bits(0x3FA9_7B4B_2476_0DEB),
    f64::from_bits(0xBFA2_B444_2C6A_6C2F),
    f64::from_bits(0x3F90_AD3A_E322_DA11),
];
/// atan of 1/2, 1, 3/2 and infinity (high and low parts), from fdlibm.
const ATAN_HI: [f64; 4] = [
    f64::from_bits(0x3FDDAC670561BB4F),
    f64::from_bits(0x3FE921FB54442D18),
    f64::from_bits(0x3FEF730BD281F69B),
    f64::from_bits(0x3FF921FB54442D18),
];
const ATAN_LO: [f64; 4] = [
    f64::from_bits(0x3C7A2B7F222F65E2),
    f64::from_bits(0x3C81A62633145C07),
    f64::from_bits(0x3C7007887AF0CBBD),
    f64::from_bits(0x3C91A62633145C07),
];

/// atan x for 0 <= x < 2^66 (fdlibm `s_atan.c`): the reduction to |x'| < 7/16
/// picks one of five Moebius maps by selects, so every lane runs the same code.
#[inline(always)]
pub fn atan_nonneg(x: f64) -> f64 {
    // Interval 0: x < 7/16, no reduction; 1: (2x - 1)/(2 + x) about atan(1/2);
    // 2: (x - 1)/(x + 1) about atan(1); 3: (x - 3/2)/(1 + 3x/2) about atan(3/2);
    // 4: -1/x about pi/2.
    let (a, b, c, d, hi, lo) = if x < 0.4375 {
        (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)
    } else if x < 0.6875 {
        (2.0, -1.0, 1.0, 2.0, ATAN_HI[0], ATAN_LO[0])
    } else if x < 1.1875 {
        (1.0, -1.0, 1.0, 1.0, ATAN_HI[1], ATAN_LO[1])
    } else if x < 2.4375 {
        (1.0, -1.5, 1.5, 1.0, ATAN_HI[2], ATAN_LO[2])
    } else {
        (0.0, -1.0, 1.0, 0.0, ATAN_HI[3], ATAN_LO[3])
    };
    let xr = (a * x + b) / (c * x + d);
    let z = xr * xr;
    let w = z * z;
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    hi - ((xr * (s1 + s2) - lo) - xr)
}

/// fdlibm's P1..P5 (shortest decimals of the same doubles).
const EXP_P: [f64; 5] = [
    1.666_666_666_666_660_2e-1,
    -2.777_777_777_701_559_3e-3,
    6.613_756_321_437_934e-5,
    -1.653_390_220_546_525_2e-6,
    4.138_136_797_057_238_5e-8,
];
const INV_LN2: f64 = std::f64::consts::LOG2_E;

/// e^x for |x| <= 708 (fdlibm `e_exp.c`): x = k ln 2 + r with |r| <= ln 2 / 2,
/// e^r from fdlibm's rational form, and 2^k built from its bits (k rounded by
/// `floor`, converted through 2^52), so there is no branch.
#[inline(always)]
pub fn exp_moderate(x: f64) -> f64 {
    let k = (x * INV_LN2 + 0.5).floor();
    let hi = x - k * LN2_HI;
    let lo = k * LN2_LO;
    let r = hi - lo;
    let t = r * r;
    let c = r - t * (EXP_P[0] + t * (EXP_P[1] + t * (EXP_P[2] + t * (EXP_P[3] + t * EXP_P[4]))));
    let y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
    // k + 1023 in [315, 1745] after the domain: its bits sit in the low mantissa
    // of k + 1023 + 2^52, and shifting them up 52 places gives 2^k.
    let biased = (k + (TWO52 + 1023.0)).to_bits() - TWO52.to_bits();
    y * f64::from_bits(biased << 52)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_is_within_two_ulp_of_the_c_library() {
        for x in arguments(-708.0, 708.0, 200_000)
            .into_iter()
            .chain(arguments(-1e-3, 1e-3, 100_000))
        {
            for x in [x, -x] {
                let (a, b) = (exp_moderate(x), x.exp());
                assert!(ulps(a, b) <= 2, "exp({x:e}): {a:e} vs {b:e}");
            }
        }
        assert_eq!(exp_moderate(0.0), 1.0);
    }

    /// Distance in units in the last place (both finite, same sign).
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    /// A reproducible spread of arguments: xorshift bits mapped into [lo, hi)
    /// both uniformly and log-uniformly.
    fn arguments(lo: f64, hi: f64, n: usize) -> Vec<f64> {
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        let mut out = Vec::with_capacity(2 * n);
        for _ in 0..n {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            out.push(lo + (hi - lo) * u);
            if lo > 0.0 {
                out.push((lo.ln() + (hi.ln() - lo.ln()) * u).exp().min(hi));
            }
        }
        out
    }

    #[test]
    fn ln_is_within_two_ulp_of_the_c_library() {
        let mut worst = 0;
        for x in arguments(f64::MIN_POSITIVE, f64::MAX, 1_000_000)
            .into_iter()
            .chain(arguments(0.5, 2.0, 1_000_000))
        {
            worst = worst.max(ulps(ln_normal(x), x.ln()));
        }
        assert!(worst <= 2, "ln: {worst} ulp");
        // Exact points and the ends of the normal range.
        assert_eq!(ln_normal(1.0), 0.0);
        assert_eq!(ln_normal(std::f64::consts::E), 1.0);
        assert!(ulps(ln_normal(f64::MIN_POSITIVE), f64::MIN_POSITIVE.ln()) <= 1);
        assert!(ulps(ln_normal(f64::MAX), f64::MAX.ln()) <= 1);
    }

    /// A table logarithm within 2 ulp of the C library's over [1.5, max] and
    /// [1.5, 4], and within 1 at ln 2 and the top of the range.
    fn check_above_1_5(what: &str, ln: impl Fn(f64) -> f64) {
        let mut worst = 0;
        for x in arguments(1.5, f64::MAX, 1_000_000)
            .into_iter()
            .chain(arguments(1.5, 4.0, 1_000_000))
        {
            worst = worst.max(ulps(ln(x), x.ln()));
        }
        assert!(worst <= 2, "{what}: {worst} ulp");
        assert!(ulps(ln(2.0), std::f64::consts::LN_2) <= 1);
        assert!(ulps(ln(f64::MAX), f64::MAX.ln()) <= 1);
    }

    #[test]
    fn table_ln_is_within_two_ulp_above_one_and_a_half() {
        check_above_1_5("table ln", ln_above_1_5);
    }

    #[test]
    fn fused_table_ln_is_within_two_ulp_above_one_and_a_half() {
        // Compiled for FMA where the processor has it (the way the prepared Lf
        // calls it); elsewhere `mul_add` is the library's exact fma, so the
        // same numbers are checked either way.
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "fma")]
        unsafe fn fused(x: f64) -> f64 {
            ln_above_1_5_fma(x)
        }
        #[cfg(target_arch = "x86_64")]
        let ln = |x: f64| {
            if std::arch::is_x86_feature_detected!("fma") {
                // SAFETY: the processor has FMA, checked just above.
                unsafe { fused(x) }
            } else {
                ln_above_1_5_fma(x)
            }
        };
        #[cfg(not(target_arch = "x86_64"))]
        let ln = ln_above_1_5_fma;
        check_above_1_5("fused table ln", ln);
    }

    #[test]
    fn ln_outside_the_normal_range_defers_to_the_standard_library() {
        assert_eq!(ln(0.0), f64::NEG_INFINITY);
        assert!(ln(-1.0).is_nan());
        assert!(ln(f64::NAN).is_nan());
        assert_eq!(ln(f64::INFINITY), f64::INFINITY);
        assert_eq!(ln(5e-324), 5e-324f64.ln());
    }

    #[test]
    fn ln_1p_is_accurate_from_zero_up() {
        let mut worst = 0;
        for x in arguments(1e-300, 1e300, 1_000_000) {
            worst = worst.max(ulps(ln_1p(x), x.ln_1p()));
        }
        assert!(worst <= 2, "ln_1p: {worst} ulp");
        assert_eq!(ln_1p(0.0), 0.0);
        assert_eq!(ln_1p(1e-300), 1e-300);
    }

    #[test]
    fn ln_1p_with_a_known_inverse_is_as_accurate() {
        // Below about 1e-8, 1 + x loses most of x's digits; the correction
        // term restores them, so a wrong sign there costs 1e-8 and more.
        let mut worst = 0;
        for x in arguments(1e-300, 1e300, 200_000) {
            let u = 1.0 + x;
            worst = worst.max(ulps(ln_1p_with_inverse(x, u, 1.0 / u), x.ln_1p()));
        }
        assert!(worst <= 2, "ln_1p_with_inverse: {worst} ulp");
    }

    #[test]
    fn sin_and_cos_are_within_two_ulp_on_the_kernel_interval() {
        let mut worst = (0, 0);
        for x in arguments(0.0, std::f64::consts::FRAC_PI_4, 1_000_000)
            .into_iter()
            .chain(arguments(1e-300, std::f64::consts::FRAC_PI_4, 1_000_000))
        {
            for x in [x, -x] {
                let (s, c) = sin_cos_kernel(x);
                worst.0 = worst.0.max(ulps(s.abs(), x.sin().abs()));
                worst.1 = worst.1.max(ulps(c, x.cos()));
            }
        }
        assert!(worst.0 <= 2 && worst.1 <= 2, "sin {} ulp, cos {} ulp", worst.0, worst.1);
        assert_eq!(sin_cos_kernel(0.0), (0.0, 1.0));
    }

    #[test]
    fn atan_is_within_two_ulp_over_its_domain() {
        let mut worst = 0;
        for x in arguments(0.0, 4.0, 1_000_000)
            .into_iter()
            .chain(arguments(1e-300, 1e19, 1_000_000))
        {
            worst = worst.max(ulps(atan_nonneg(x), x.atan()));
        }
        assert!(worst <= 2, "atan: {worst} ulp");
        assert_eq!(atan_nonneg(0.0), 0.0);
        assert_eq!(atan_nonneg(1.0), std::f64::consts::FRAC_PI_4);
    }
}
