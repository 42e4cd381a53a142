//! Elastic-perfectly-plastic deviatoric stress: the Jaumann rate of Hooke's
//! law, then von Mises radial return (Wilkins 1964).
//!
//! The deviator S is traceless, so three components (xx, yy, xy) and
//! S_zz = -(S_xx + S_yy) describe it. The out-of-plane strain rate enters the
//! trace: 0 in plane strain, v_r / r (the hoop rate) in axisymmetry, so the
//! hoop stress takes part in the yield test.
//!
//! ```text
//! dS/dt = 2 G (D - tr(D)/3 I) + W S + S W^T,   D, W = sym, skew of grad v
//! J2 = (S_xx^2 + S_yy^2 + S_zz^2)/2 + S_xy^2;  if sqrt(3 J2) > Y0: S *= Y0 / sqrt(3 J2)
//! ```

/// Deviatoric stress (Pa): xx, yy, xy.
pub type Deviator = [f64; 3];

/// The von Mises equivalent stress sqrt(3 J2) (Pa).
#[inline]
pub fn von_mises(s: &Deviator) -> f64 {
    let szz = -(s[0] + s[1]);
    (1.5 * (s[0] * s[0] + s[1] * s[1] + szz * szz) + 3.0 * s[2] * s[2]).sqrt()
}

/// One explicit step of the deviator over dt (s) for velocity gradient
/// `grad_v[a][b]` = d v_a / d x_b (1/s), out-of-plane strain rate `d_zz`
/// (1/s), shear modulus G (Pa) and yield stress Y0 (Pa). Returns the new
/// deviator and the plastic strain increment (Y_trial - Y0)/(3 G).
#[inline]
pub fn update(
    s: &Deviator,
    grad_v: &[[f64; 2]; 2],
    d_zz: f64,
    dt: f64,
    shear: f64,
    yield_stress: f64,
) -> (Deviator, f64) {
    let (dxx, dyy) = (grad_v[0][0], grad_v[1][1]);
    let dxy = 0.5 * (grad_v[0][1] + grad_v[1][0]);
    let wxy = 0.5 * (grad_v[0][1] - grad_v[1][0]);
    let third = (dxx + dyy + d_zz) / 3.0;
    // (W S + S W^T) with W = [[0, wxy], [-wxy, 0]].
    let rot_xx = 2.0 * wxy * s[2];
    let rot_yy = -2.0 * wxy * s[2];
    let rot_xy = wxy * (s[1] - s[0]);
    let trial = [
        s[0] + dt * (2.0 * shear * (dxx - third) + rot_xx),
        s[1] + dt * (2.0 * shear * (dyy - third) + rot_yy),
        s[2] + dt * (2.0 * shear * dxy + rot_xy),
    ];
    let eq = von_mises(&trial);
    if eq > yield_stress && eq > 0.0 {
        let f = yield_stress / eq;
        (
            [trial[0] * f, trial[1] * f, trial[2] * f],
            (eq - yield_stress) / (3.0 * shear),
        )
    } else {
        (trial, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Aluminium-1 of Shaw (2012) Table 1: E 68.9 GPa, nu 0.33, Y0 0.4 GPa.
    const E: f64 = 68.9e9;
    const NU: f64 = 0.33;
    const Y0: f64 = 0.4e9;

    #[test]
    fn uniaxial_strain_yields_at_the_hugoniot_elastic_limit() {
        // Compress along x only: elastic until 2 G eps = Y0, then sqrt(3 J2) = Y0
        // exactly; the total stress at yield is the HEL, Y0 (1 - nu)/(1 - 2 nu).
        let g = E / (2.0 * (1.0 + NU));
        let k = E / (3.0 * (1.0 - 2.0 * NU));
        let rate = -1e4;
        let dt = 1e-10;
        let mut s = [0.0; 3];
        let mut strain = 0.0;
        let mut yielded_at = None;
        let mut plastic = 0.0;
        for _ in 0..20_000 {
            let (next, dep) = update(&s, &[[rate, 0.0], [0.0, 0.0]], 0.0, dt, g, Y0);
            strain += rate * dt;
            if dep > 0.0 && yielded_at.is_none() {
                yielded_at = Some(strain);
            }
            plastic += dep;
            s = next;
        }
        let eps_y = yielded_at.unwrap().abs();
        assert!((eps_y / (Y0 / (2.0 * g)) - 1.0).abs() < 2e-3, "yield strain {eps_y}");
        assert!((von_mises(&s) / Y0 - 1.0).abs() < 1e-12);
        let hel = k * eps_y + (2.0 / 3.0) * Y0;
        let want = Y0 * (1.0 - NU) / (1.0 - 2.0 * NU);
        assert!((hel / want - 1.0).abs() < 3e-3, "HEL {hel} vs {want}");
        // Past yield, the plastic strain grows with the imposed strain.
        assert!(plastic > 0.0 && plastic < strain.abs());
    }

    #[test]
    fn a_rigid_rotation_rotates_the_stress_and_keeps_its_invariant() {
        // v = omega x (-y, x): grad v = [[0, -omega], [omega, 0]]. After a quarter
        // turn, S_xx and S_yy swap and S_xy changes sign.
        let omega = 1e3;
        let n = 200_000;
        let dt = std::f64::consts::FRAC_PI_2 / omega / n as f64;
        let s0 = [1e8, -3e7, 2e7];
        let mut s = s0;
        for _ in 0..n {
            s = update(&s, &[[0.0, -omega], [omega, 0.0]], 0.0, dt, 26e9, 1e12).0;
        }
        let (a, b) = (von_mises(&s), von_mises(&s0));
        assert!((a / b - 1.0).abs() < 1e-4, "J2 drifts: {a} vs {b}");
        assert!(
            (s[0] - s0[1]).abs() < 1e-4 * b && (s[1] - s0[0]).abs() < 1e-4 * b && (s[2] + s0[2]).abs() < 1e-4 * b,
            "{s:?}"
        );
    }

    #[test]
    fn the_hoop_rate_takes_part_in_the_yield_test() {
        // Only a hoop strain rate: the in-plane deviator still loads (through the
        // trace), and the return brings sqrt(3 J2) to Y0, S_zz included.
        let g = 26e9;
        let (s, dep) = update(&[0.0; 3], &[[0.0, 0.0], [0.0, 0.0]], 1e5, 1e-6, g, Y0);
        assert!(dep > 0.0);
        assert!((von_mises(&s) / Y0 - 1.0).abs() < 1e-12);
        assert!(s[0] < 0.0 && (s[0] - s[1]).abs() < 1e-6 * Y0);
    }
}
