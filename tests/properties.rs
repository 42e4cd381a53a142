//! Property tests of the model (docs/physics.md, motion).

mod common;

use penfit::b0::LawLibrary;
use penfit::nose::{Hemisphere, Nose};
use penfit::{A0Law, PreparedScene, Projectile, Scene, Target};
use proptest::prelude::*;

fn lf(v0: f64, m: f64, d: f64, y0: f64, rho: f64) -> (f64, f64) {
    let t = Target::new("t", rho, 68.9e9, 0.33, y0).unwrap();
    let p = Projectile::new(m, d, Nose::Hemisphere(Hemisphere), 0.1).unwrap();
    let law = LawLibrary::shipped().resolve("forrestal1988", None).unwrap();
    let s = PreparedScene::new(Scene::new(t, p, vec![], law, A0Law::Bishop)).unwrap();
    let r = s.predict(v0).unwrap().result;
    (r.stop.depth().unwrap(), r.stop.time().unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn depth_rises_with_speed_and_mass(v0 in 1.0f64..3000.0, m in 1e-3f64..1.0, dv in 1.0f64..500.0, fm in 1.01f64..3.0) {
        let (base, _) = lf(v0, m, 7e-3, 0.4e9, 2710.0);
        prop_assert!(lf(v0 + dv, m, 7e-3, 0.4e9, 2710.0).0 > base);
        prop_assert!(lf(v0, m * fm, 7e-3, 0.4e9, 2710.0).0 > base);
    }

    #[test]
    fn depth_falls_with_strength_and_density(v0 in 10.0f64..3000.0, y0 in 1e7f64..2e9, rho in 1000.0f64..10000.0, f in 1.01f64..3.0) {
        let (base, _) = lf(v0, 0.02, 7e-3, y0, rho);
        prop_assert!(lf(v0, 0.02, 7e-3, y0 * f, rho).0 < base);
        prop_assert!(lf(v0, 0.02, 7e-3, y0, rho * f).0 < base);
    }

    #[test]
    fn mass_and_diameter_enter_only_through_m_over_d_squared(v0 in 1.0f64..3000.0, m in 1e-3f64..1.0, d in 1e-3f64..0.05, s in 0.1f64..10.0) {
        let (l1, t1) = lf(v0, m, d, 0.4e9, 2710.0);
        let (l2, t2) = lf(v0, m * s * s, d * s, 0.4e9, 2710.0);
        prop_assert!((l2 / l1 - 1.0).abs() < 1e-12 && (t2 / t1 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn history_is_monotone_and_ends_at_lf(v0 in 1.0f64..3000.0, m in 1e-3f64..1.0, md in proptest::bool::ANY) {
        let t = Target::new("t", 2710.0, 68.9e9, 0.33, 0.4e9).unwrap();
        let p = Projectile::new(m, 7e-3, Nose::Hemisphere(Hemisphere), 0.1).unwrap();
        let law = LawLibrary::shipped().resolve(if md { "masri-durban" } else { "quartic-0.4gpa" }, None).unwrap();
        let s = PreparedScene::new(Scene::new(t, p, vec![], law, A0Law::Bishop)).unwrap();
        let r = s.predict(v0).unwrap().result;
        let (lf, tf) = (r.stop.depth().unwrap(), r.stop.time().unwrap());
        prop_assert!(tf > 0.0 && lf > 0.0);
        let h = s.history(v0, 101, None).unwrap();
        for w in h.depth.windows(2) { prop_assert!(w[1] >= w[0]); }
        for w in h.velocity.windows(2) { prop_assert!(w[1] <= w[0]); }
        prop_assert!((h.depth[100] / lf - 1.0).abs() < 1e-8);
        prop_assert!((h.time[100] / tf - 1.0).abs() < 1e-8);
    }
}
