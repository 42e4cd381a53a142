//! Each nose's closed form against the adaptive quadrature of the same shape's
//! parametric profile (docs/physics.md, nose factors: "verified against that quadrature
//! to 1e-12"), and the limits of each shape.

use penfit::nose::{integrate_curve, Cone, Flat, Hemisphere, Interpolation, Nose, NoseCurve, Ogive, Profile};
use penfit::tolerance::accept::NOSE_CLOSED_VS_QUADRATURE_REL;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn check<C: NoseCurve>(curve: &C, closed: penfit::nose::NoseFactors, mu: f64, what: &str) {
    let q = integrate_curve(curve, mu, None).unwrap();
    assert!(
        rel(q.ka, closed.ka) < NOSE_CLOSED_VS_QUADRATURE_REL,
        "{what} mu={mu}: kA {} vs {}",
        q.ka,
        closed.ka
    );
    assert!(
        rel(q.kb, closed.kb) < NOSE_CLOSED_VS_QUADRATURE_REL,
        "{what} mu={mu}: kB {} vs {}",
        q.kb,
        closed.kb
    );
}

const FRICTIONS: [f64; 5] = [0.0, 0.04, 0.1, 0.125, 0.5];

#[test]
fn hemisphere_closed_form_equals_quadrature() {
    for mu in FRICTIONS {
        check(&Hemisphere, Hemisphere.factors(mu), mu, "hemisphere");
    }
}

#[test]
fn cone_closed_form_equals_quadrature_including_near_0_and_90_degrees() {
    for deg in [1e-3, 1.0, 18.352, 45.0, 80.0, 89.999] {
        let c = Cone::new(f64::to_radians(deg)).unwrap();
        for mu in FRICTIONS {
            check(&c, c.factors(mu), mu, &format!("cone {deg} deg"));
        }
    }
}

#[test]
fn ogive_closed_form_equals_quadrature_from_crh_half_to_the_switch() {
    for crh in [0.5, 0.75, 1.0, 3.0, 10.0, 50.0, penfit::nose::CLOSED_FORM_MAX_CRH] {
        let o = Ogive::new(crh).unwrap();
        for mu in FRICTIONS {
            let closed = o.factors(mu);
            assert_eq!(closed.method, penfit::nose::NoseMethod::ClosedForm);
            check(&o, closed, mu, &format!("ogive CRH {crh}"));
        }
    }
}

#[test]
fn ogive_at_crh_one_half_is_the_hemisphere() {
    for mu in FRICTIONS {
        let o = Ogive::new(0.5).unwrap().factors(mu);
        let h = Hemisphere.factors(mu);
        assert!(
            rel(o.ka, h.ka) < 1e-14 && rel(o.kb, h.kb) < 1e-14,
            "mu={mu}: {o:?} vs {h:?}"
        );
    }
}

#[test]
fn physics_md_ogive_values() {
    // docs/physics.md, nose factors: psi = 3, mu = 0.04 gives kA = 1.18006, kB = 0.117717.
    let f = Ogive::new(3.0).unwrap().factors(0.04);
    assert!((f.ka - 1.18006).abs() < 5e-6, "{}", f.ka);
    assert!((f.kb - 0.117717).abs() < 5e-7, "{}", f.kb);
}

#[test]
fn cone_limits_are_documented_numbers_not_nan() {
    // 90 deg is the flat face.
    let flat = Cone::new(std::f64::consts::FRAC_PI_2).unwrap().factors(0.3);
    assert!((flat.ka - 1.0).abs() < 1e-15 && (flat.kb - 1.0).abs() < 1e-15);
    let near_flat = Cone::new(89.999f64.to_radians()).unwrap().factors(0.1);
    assert!((near_flat.ka - 1.0).abs() < 1e-5 && (near_flat.kb - 1.0).abs() < 1e-5);
    // 1e-3 deg: a needle; friction along the flank dominates kA = 1 + mu cot(phi).
    let needle = Cone::new(1e-3f64.to_radians()).unwrap().factors(0.1);
    assert!((needle.ka - (1.0 + 0.1 / (1e-3f64.to_radians()).tan())).abs() < 1e-9);
    assert!(needle.kb.is_finite() && needle.kb > 0.0 && needle.kb < 1e-3);
    // Without friction the needle has kA = 1 and kB = sin^2 -> 0.
    let bare = Cone::new(1e-3f64.to_radians()).unwrap().factors(0.0);
    assert_eq!(bare.ka, 1.0);
    assert!(bare.kb < 1e-9);
    assert!(Cone::new(0.0).is_err() && Cone::new(1.6).is_err() && Cone::new(f64::NAN).is_err());
}

#[test]
fn extreme_ogive_switches_to_quadrature_where_the_closed_form_cancels() {
    // At CRH 1e4 the closed-form kB has lost 2 log10(psi) digits (documented in
    // nose/ogive.rs); the factors come from the quadrature there.
    let o = Ogive::new(1e4).unwrap();
    let f = o.factors(0.1);
    assert_eq!(f.method, penfit::nose::NoseMethod::Quadrature);
    let closed = o.closed_form(0.1);
    assert!(rel(f.ka, closed.ka) < 1e-10, "{f:?} vs {closed:?}");
    assert!(
        rel(f.kb, closed.kb) < 1e-7 && rel(f.kb, closed.kb) > 1e-10,
        "{f:?} vs {closed:?}"
    );
    // The quadrature converges to itself at a tighter tolerance.
    let tight = integrate_curve(&o, 0.1, Some(1e-14)).unwrap();
    assert!(rel(f.kb, tight.kb) < 1e-12);
    // Without friction nothing cancels: kB = (8 psi - 1)/(24 psi^2).
    assert!(rel(o.factors(0.0).kb, (8e4 - 1.0) / 24e8) < 1e-12);
    assert!(Ogive::new(0.49).is_err());
}

#[test]
fn spline_profile_through_sampled_hemisphere_converges() {
    let exact = Hemisphere.factors(0.1);
    let mut last_err = f64::INFINITY;
    for n in [10, 40, 160] {
        let pts = (0..=n)
            .map(|i| {
                let s = std::f64::consts::FRAC_PI_2 * i as f64 / n as f64;
                [1.0 - s.cos(), s.sin()]
            })
            .collect();
        let p = Profile::new(pts, Interpolation::Spline).unwrap();
        let f = p.factors(0.1).unwrap();
        let err = rel(f.ka, exact.ka).max(rel(f.kb, exact.kb));
        assert!(
            err < last_err / 4.0,
            "n={n}: error {err} did not fall fast enough from {last_err}"
        );
        last_err = err;
    }
    assert!(last_err < 1e-5, "{last_err}");
}

#[test]
fn linear_profile_of_a_truncated_cone() {
    // A blunted cone: flat tip of radius 0.3 then a 30 deg cone to radius 1.
    let phi = 30f64.to_radians();
    let pts = vec![[0.0, 0.0], [0.0, 0.3], [0.7 / phi.tan(), 1.0]];
    let f = Profile::new(pts, Interpolation::Linear).unwrap().factors(0.0).unwrap();
    // Area-weighted: the tip (area 0.09) has kB = 1, the cone annulus (0.91) has sin^2(phi).
    assert!((f.kb - (0.09 + 0.91 * phi.sin().powi(2))).abs() < 1e-14, "{}", f.kb);
    assert_eq!(f.method, penfit::nose::NoseMethod::ExactSegments);
}

#[test]
fn flat_nose_ignores_friction_and_negative_friction_is_refused() {
    assert_eq!(Nose::Flat(Flat).factors(0.5).unwrap().ka, 1.0);
    assert!(Nose::Flat(Flat).factors(-0.1).is_err());
    assert!(Nose::Hemisphere(Hemisphere).factors(f64::NAN).is_err());
}
