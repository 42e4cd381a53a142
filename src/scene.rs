//! A scene: one case to compute. A target, a projectile, impact speeds, the A0 and
//! b0 laws, and the solver. [`PreparedScene`] computes everything that does not
//! depend on the speed once (nose factors, A0*Y0), so each speed costs only the
//! b0 law and the solver.

use crate::b0::{B0AtShot, B0Law, NamedLaw};
use crate::cavity::A0Law;
use crate::error::PhysicsError;
use crate::nose::NoseFactors;
use crate::projectile::Projectile;
use crate::solver::{DepthKernel, Final, History, Inertia, Motion, Solver, SolverChoice};
use crate::target::Target;
use crate::tolerance::{QUADRATURE_DEFAULT_REL, RIGID_LIMIT_V_OVER_C};
use crate::warning::Warning;

/// One case to compute.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The target.
    pub target: Target,
    /// The projectile.
    pub projectile: Projectile,
    /// Impact speeds v0 (m/s).
    pub speeds: Vec<f64>,
    /// The b0 law.
    pub b0: NamedLaw,
    /// The A0 law.
    pub a0: A0Law,
    /// Which solver.
    pub solver: SolverChoice,
    /// Relative tolerance of the numerical solvers.
    pub rel_tol: f64,
}

impl Scene {
    /// A scene with the automatic solver and the default tolerance.
    pub fn new(target: Target, projectile: Projectile, speeds: Vec<f64>, b0: NamedLaw, a0: A0Law) -> Self {
        Scene {
            target,
            projectile,
            speeds,
            b0,
            a0,
            solver: SolverChoice::Auto,
            rel_tol: QUADRATURE_DEFAULT_REL,
        }
    }
}

/// The prediction for one impact speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Impact speed v0 (m/s).
    pub v0: f64,
    /// b0 for this shot.
    pub b0: B0AtShot,
    /// Lf, tf and how they were computed.
    pub result: Final,
    /// Cautions.
    pub warnings: Vec<Warning>,
}

/// A scene with its speed-independent parts computed.
#[derive(Debug, Clone, PartialEq)]
pub struct PreparedScene {
    scene: Scene,
    factors: NoseFactors,
    a0: Option<f64>,
    strength_force: f64,
    inertia_per_b0: f64,
    kernel: DepthKernel,
    /// The b0 law as a quartic, read only when `path` is not `Checked`.
    quartic: QuarticB0,
    path: DepthPath,
}

/// A b0 law set by the impact speed, copied out of the law so the hot path of
/// [`PreparedScene::depth`] reads no heap memory and takes no branch on the law:
/// a polynomial of degree <= 4 (constants included), zero-padded, with its
/// coefficients multiplied by k_per_b0/F0 so that it gives x/v0^2 (x = k v0^2/F0).
#[derive(Debug, Clone, Copy, PartialEq)]
struct QuarticB0 {
    c: [f64; 5],
    center: f64,
    inv_scale: f64,
    /// -center/scale, so that u = v0/scale - center/scale is one fused step.
    u_at_rest: f64,
}

impl QuarticB0 {
    /// What `PreparedScene::quartic` holds when no quartic applies (never
    /// read; zeros, not NaN, so that equal scenes compare equal).
    const UNUSED: QuarticB0 = QuarticB0 {
        c: [0.0; 5],
        center: 0.0,
        inv_scale: 0.0,
        u_at_rest: 0.0,
    };

    /// None for a law that is not a polynomial of degree <= 4 in the impact
    /// speed, or for a forced solver.
    fn new(law: &B0Law, solver: SolverChoice, x_per_b0_v2: f64) -> Option<Self> {
        if solver != SolverChoice::Auto {
            return None;
        }
        let (coefficients, center, scale) = match law {
            B0Law::Constant(c) => (vec![c.value()], 0.0, 1.0),
            B0Law::Polynomial(p) if p.degree() <= 4 => (p.coefficients().to_vec(), p.center(), p.scale()),
            _ => return None,
        };
        let mut c = [0.0; 5];
        for (slot, b) in c.iter_mut().zip(&coefficients) {
            *slot = b * x_per_b0_v2;
        }
        Some(QuarticB0 {
            c,
            center,
            inv_scale: 1.0 / scale,
            u_at_rest: -center / scale,
        })
    }
}

/// The path [`PreparedScene::depth`] takes, chosen once when the scene is
/// prepared so that a call tests one byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DepthPath {
    /// The quartic, compiled for fused multiply-add (the processor has it).
    #[cfg(target_arch = "x86_64")]
    QuarticFma,
    /// The quartic, portable.
    Quartic,
    /// [`PreparedScene::predict`]: an instantaneous law, a forced solver, a
    /// polynomial of degree > 4 or the bounded form.
    Checked,
}

impl PreparedScene {
    /// Computes the nose factors and A0*Y0 once.
    ///
    /// # Errors
    /// [`PhysicsError`] if the rel_tol is not in (0, 1), a speed is negative or
    /// not finite, or the A0 law or nose factors fail.
    pub fn new(scene: Scene) -> Result<Self, PhysicsError> {
        if !(scene.rel_tol > 0.0 && scene.rel_tol < 1.0) {
            return Err(crate::error::ParamError::new("solver relative tolerance", scene.rel_tol, "in (0, 1)").into());
        }
        for &v in &scene.speeds {
            crate::error::non_negative("impact velocity v0 (m/s)", v)?;
        }
        let p = &scene.projectile;
        let factors = p.nose().factors(p.friction())?;
        let a0 = scene.a0.a0(&scene.target)?;
        let strength = scene.a0.strength(&scene.target)?;
        let strength_force = p.area() * factors.ka * strength;
        let inertia_per_b0 = p.area() * factors.kb * scene.target.density();
        let kernel = DepthKernel::new(scene.projectile.mass(), strength_force);
        let quartic = QuarticB0::new(
            &scene.b0.law,
            scene.solver,
            inertia_per_b0 * kernel.inverse_strength_force(),
        );
        let path = match quartic {
            None => DepthPath::Checked,
            #[cfg(target_arch = "x86_64")]
            Some(_) if std::arch::is_x86_feature_detected!("fma") => DepthPath::QuarticFma,
            Some(_) => DepthPath::Quartic,
        };
        Ok(PreparedScene {
            quartic: quartic.unwrap_or(QuarticB0::UNUSED),
            path,
            scene,
            factors,
            a0,
            strength_force,
            inertia_per_b0,
            kernel,
        })
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    /// kA and kB.
    pub fn factors(&self) -> NoseFactors {
        self.factors
    }
    /// A0 (None when Y0 = 0).
    pub fn a0(&self) -> Option<f64> {
        self.a0
    }
    /// k per unit b0: (pi D0^2/4) kB rho_t (kg/m).
    pub fn inertia_per_b0(&self) -> f64 {
        self.inertia_per_b0
    }
    /// F0 = (pi D0^2/4) kA A0 Y0 (N).
    pub fn strength_force(&self) -> f64 {
        self.strength_force
    }

    /// The equation of motion at impact speed v0, with b0 and warnings.
    ///
    /// # Errors
    /// [`PhysicsError`] if b0 is unusable at v0 or v0 is invalid.
    pub fn motion(&self, v0: f64) -> Result<(Motion, B0AtShot, Vec<Warning>), PhysicsError> {
        crate::error::non_negative("impact velocity v0 (m/s)", v0)?;
        let s = &self.scene;
        let (b0, mut warnings) = s.b0.law.at_shot(&s.b0.name, v0, &s.target)?;
        let inertia = match b0 {
            B0AtShot::Impact(b) => Inertia::Constant(self.inertia_per_b0 * b),
            B0AtShot::Instantaneous { b0_at_rest, slope } => Inertia::Linear {
                k0: self.inertia_per_b0 * b0_at_rest,
                k1: self.inertia_per_b0 * slope,
            },
        };
        let ratio = v0 / s.target.wave_speed();
        if ratio > RIGID_LIMIT_V_OVER_C {
            warnings.push(Warning::NotRigid { v0, ratio });
        }
        Ok((
            Motion::new(s.projectile.mass(), v0, self.strength_force, inertia)?,
            b0,
            warnings,
        ))
    }

    /// Lf alone (m) at v0, the cheapest path: for a b0 set by the impact speed it
    /// is one b0 evaluation and one closed form, with no warnings collected.
    /// `None` if the projectile never stops.
    ///
    /// # Errors
    /// As [`PreparedScene::motion`], and the quadrature's errors for an
    /// instantaneous law.
    #[inline(always)]
    pub fn depth(&self, v0: f64) -> Result<Option<f64>, PhysicsError> {
        #[cfg(target_arch = "x86_64")]
        if self.path == DepthPath::QuarticFma {
            // SAFETY: the processor has FMA, checked when the scene was prepared.
            return match unsafe { self.depth_common_fma(v0) } {
                Some(depth) => Ok(Some(depth)),
                None => self.depth_slow(v0),
            };
        }
        self.depth_portable(v0)
    }

    /// [`PreparedScene::depth`] without FMA: the quartic in plain arithmetic,
    /// or the checked path. On x86-64 it is kept out of line, so that a loop
    /// over `depth` stays one test and one call on a processor with FMA (with
    /// it inlined, the compiler kept this path's values live across the FMA
    /// call and the prepared Lf took 11.9 ns against 11.1).
    #[cfg_attr(target_arch = "x86_64", inline(never))]
    #[cfg_attr(not(target_arch = "x86_64"), inline(always))]
    fn depth_portable(&self, v0: f64) -> Result<Option<f64>, PhysicsError> {
        if self.path == DepthPath::Quartic {
            let QuarticB0 {
                c: [c0, c1, c2, c3, c4],
                center,
                inv_scale,
                ..
            } = self.quartic;
            // The coefficients carry k_per_b0/F0, so the polynomial gives x/v0^2
            // directly: Lf = (m/(2 F0)) (v0^2/x) ln(1 + x).
            let u = (v0 - center) * inv_scale;
            let u2 = u * u;
            let x_per_v2 = (c0 + c1 * u) + u2 * (c2 + c3 * u) + (u2 * u2) * c4;
            // A b0 or v0 that is negative, infinite or NaN makes x leave the common
            // range, so the checked path below sees it and reports it.
            if let Some(depth) = self.kernel.depth_common_x(v0, x_per_v2) {
                return Ok(Some(depth));
            }
        }
        self.depth_slow(v0)
    }

    /// Lf (m) at each speed into `out` (same length): [`PreparedScene::depth`]
    /// for a whole sweep, with `f64::INFINITY` where the projectile never
    /// stops. For a b0 set by the impact speed the common case runs as one
    /// branch-free loop that the compiler vectorises (2 lanes with SSE2, 4 with
    /// AVX2, chosen at run time); speeds outside it take the checked scalar path.
    ///
    /// # Errors
    /// The first failing speed's error, as [`PreparedScene::depth`].
    ///
    /// # Panics
    /// If `out` and `speeds` differ in length.
    pub fn depths_into(&self, speeds: &[f64], out: &mut [f64]) -> Result<(), PhysicsError> {
        assert_eq!(speeds.len(), out.len(), "depths_into: one output per speed");
        if self.path != DepthPath::Checked {
            let QuarticB0 {
                c, center, inv_scale, ..
            } = self.quartic;
            let lanes = SweepLanes {
                c,
                center,
                inv_scale,
                half_mass_per_f0: 0.5 * self.scene.projectile.mass() * self.kernel.inverse_strength_force(),
            };
            #[cfg(target_arch = "x86_64")]
            {
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the processor has AVX2, checked just above.
                    unsafe { sweep_avx2(&lanes, speeds, out) };
                } else {
                    sweep(&lanes, speeds, out);
                }
            }
            #[cfg(not(target_arch = "x86_64"))]
            sweep(&lanes, speeds, out);
        } else {
            out.fill(f64::NAN);
        }
        for (o, &v) in out.iter_mut().zip(speeds) {
            if o.is_nan() {
                *o = self.depth(v)?.unwrap_or(f64::INFINITY);
            }
        }
        Ok(())
    }

    /// [`PreparedScene::depths_into`] into a new vector.
    ///
    /// # Errors
    /// As [`PreparedScene::depths_into`].
    pub fn depths(&self, speeds: &[f64]) -> Result<Vec<f64>, PhysicsError> {
        let mut out = vec![0.0; speeds.len()];
        self.depths_into(speeds, &mut out)?;
        Ok(out)
    }

    /// The common case of [`PreparedScene::depth`] compiled for fused
    /// multiply-add: the b0 polynomial in Estrin's form and the logarithm
    /// fuse, and everything is inlined into one call (the C library's
    /// logarithm is a call of its own, after which the caller reloads what the
    /// call may have clobbered). None outside the common case.
    ///
    /// # Safety
    /// The processor must have FMA; `path` is `QuarticFma` only if it does.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma")]
    unsafe fn depth_common_fma(&self, v0: f64) -> Option<f64> {
        let QuarticB0 {
            c: [c0, c1, c2, c3, c4],
            inv_scale,
            u_at_rest,
            ..
        } = self.quartic;
        // u in one fused step, and the quartic as a quadratic in u^2 whose
        // coefficients are linear in u: 20 cycles from v0 with 5-cycle FMAs.
        let u = v0.mul_add(inv_scale, u_at_rest);
        let u2 = u * u;
        let x_per_v2 = u2.mul_add(u2.mul_add(c4, c3.mul_add(u, c2)), c1.mul_add(u, c0));
        self.kernel.depth_common_x_fma(v0, x_per_v2)
    }

    /// The general path of [`PreparedScene::depth`]: an instantaneous law, a forced
    /// solver, or an input the fast path refuses (which then gets its error).
    #[cold]
    fn depth_slow(&self, v0: f64) -> Result<Option<f64>, PhysicsError> {
        Ok(self.predict(v0)?.result.stop.depth())
    }

    /// Lf and tf at v0.
    ///
    /// # Errors
    /// As [`PreparedScene::motion`] and [`Motion::solve`].
    pub fn predict(&self, v0: f64) -> Result<Prediction, PhysicsError> {
        let (motion, b0, warnings) = self.motion(v0)?;
        let result = motion.solve(self.scene.solver, self.scene.rel_tol)?;
        Ok(Prediction {
            v0,
            b0,
            result,
            warnings,
        })
    }

    /// Predictions at every speed of the scene.
    ///
    /// # Errors
    /// The first failing speed's error.
    pub fn predict_all(&self) -> Result<Vec<Prediction>, PhysicsError> {
        self.scene.speeds.iter().map(|&v| self.predict(v)).collect()
    }

    /// A time history at v0 with `samples` points.
    ///
    /// # Errors
    /// As [`Motion::history`].
    pub fn history(&self, v0: f64, samples: usize, t_end: Option<f64>) -> Result<History, PhysicsError> {
        let (motion, _, _) = self.motion(v0)?;
        motion.history(samples, t_end, self.scene.solver, self.scene.rel_tol)
    }

    /// The solver that will run for the final state at v0.
    ///
    /// # Errors
    /// As [`PreparedScene::motion`].
    pub fn solver_for(&self, v0: f64) -> Result<Solver, PhysicsError> {
        self.motion(v0)?.0.final_solver(self.scene.solver)
    }
}

/// What one lane of the vectorised sweep needs.
struct SweepLanes {
    c: [f64; 5],
    center: f64,
    inv_scale: f64,
    half_mass_per_f0: f64,
}

/// Lf for x = k v0^2/F0 in [0.5, 1e15) and v0 >= 0, else NaN (the caller's
/// cue to take the checked path). No branches, so the loop vectorises; the
/// logarithm is fdlibm's, whose division vectorises where a table would need
/// a gather.
#[inline(always)]
fn sweep(l: &SweepLanes, speeds: &[f64], out: &mut [f64]) {
    let [c0, c1, c2, c3, c4] = l.c;
    for (o, &v0) in out.iter_mut().zip(speeds) {
        let u = (v0 - l.center) * l.inv_scale;
        let u2 = u * u;
        let v2 = v0 * v0;
        let x = ((c0 + c1 * u) + u2 * (c2 + c3 * u) + (u2 * u2) * c4) * v2;
        let ok = (0.5..1e15).contains(&x) & (v0 >= 0.0);
        let xs = if ok { x } else { 1.0 };
        let d = crate::numerics::fastmath::ln_normal(1.0 + xs) * (l.half_mass_per_f0 * v2 / xs);
        *o = if ok { d } else { f64::NAN };
    }
}

/// [`sweep`] compiled for AVX2.
///
/// # Safety
/// The processor must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn sweep_avx2(l: &SweepLanes, speeds: &[f64], out: &mut [f64]) {
    sweep(l, speeds, out);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::b0::LawLibrary;
    use crate::nose::{Flat, Nose};
    use crate::TargetLibrary;

    /// A law with no quartic (Masri-Durban's depends on the instantaneous
    /// speed) takes the checked path, and two such scenes compare equal.
    #[test]
    fn a_scene_without_a_quartic_takes_the_checked_path_and_equals_itself() {
        let t = TargetLibrary::shipped().get("aluminium-1").unwrap().clone();
        let law = LawLibrary::shipped()
            .resolve("masri-durban", Some("aluminium-1"))
            .unwrap();
        let p = Projectile::new(3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0).unwrap();
        let scene = Scene::new(t, p, vec![], law, A0Law::Bishop);
        let a = PreparedScene::new(scene.clone()).unwrap();
        assert_eq!(a.path, DepthPath::Checked);
        assert_eq!(a, PreparedScene::new(scene).unwrap());
        let d = a.depth(1000.0).unwrap().unwrap();
        assert_eq!(Some(d), a.predict(1000.0).unwrap().result.stop.depth());
    }

    /// Each quartic path, forced in turn on any machine (the FMA one only
    /// where the processor has it), equals the checked prediction at every
    /// speed of a dense sweep, and refuses what the checked path refuses.
    #[test]
    fn every_depth_path_equals_the_checked_prediction() {
        // The shipped polynomials are in raw powers of v0 (center 0), so a
        // centred quartic, as `penfit fit` writes them, is checked as well.
        let centred = NamedLaw {
            name: "centred quartic".into(),
            source: "test".into(),
            target: None,
            law: B0Law::Polynomial(
                crate::b0::Polynomial::centered(
                    vec![1.0, 0.1, -0.05, 0.02, -0.01],
                    1500.0,
                    1000.0,
                    Some((500.0, 2500.0)),
                )
                .unwrap(),
            ),
        };
        let library = LawLibrary::shipped();
        for (target, law) in [
            ("aluminium-1", library.resolve("quartic", Some("aluminium-1")).unwrap()),
            ("aluminium-2", library.resolve("linear", Some("aluminium-2")).unwrap()),
            (
                "aluminium-1",
                library.resolve("forrestal1988", Some("aluminium-1")).unwrap(),
            ),
            ("aluminium-2", centred),
        ] {
            let t = TargetLibrary::shipped().get(target).unwrap().clone();
            let p = Projectile::new(3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.1).unwrap();
            let prepared = PreparedScene::new(Scene::new(t, p, vec![], law, A0Law::Bishop)).unwrap();
            assert_ne!(prepared.path, DepthPath::Checked, "{target}: a quartic law");
            let mut paths = vec![DepthPath::Quartic];
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("fma") {
                paths.push(DepthPath::QuarticFma);
            }
            for path in paths {
                let s = PreparedScene {
                    path,
                    ..prepared.clone()
                };
                let mut speeds: Vec<f64> = (0..4000).map(|i| 0.77 * i as f64).collect();
                speeds.extend([1e-9, 1e-3, 5e3, 1e5, f64::MAX]);
                for v0 in speeds {
                    let full = s.predict(v0).map(|p| p.result.stop.depth());
                    match (s.depth(v0), full) {
                        (Ok(Some(a)), Ok(Some(b))) => assert!(
                            a == b || ((a - b) / b).abs() < 8.0 * f64::EPSILON,
                            "{target} {path:?} v0 {v0}: {a} vs {b}"
                        ),
                        // Both refuse (b0 is not finite at f64::MAX; compared as
                        // text, since the error holds that NaN), or both never stop.
                        (fast, full) => {
                            assert_eq!(format!("{fast:?}"), format!("{full:?}"), "{target} {path:?} v0 {v0}")
                        }
                    }
                }
                assert_eq!(s.depth(-0.0).unwrap(), Some(0.0), "{path:?}");
                for bad in [-1.0, -1e-300, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    assert!(s.depth(bad).is_err(), "{target} {path:?}: v0 {bad} is refused");
                }
            }
        }
    }
}
