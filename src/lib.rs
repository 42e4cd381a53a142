//! # penfit
//!
//! Fit, check and propagate the uncertainty of rigid-projectile penetration models:
//! the cavity-expansion resistive force of Shaw (2012), Mechanics of Materials
//! 50:22-35, with its nose factors, closed-form motion and velocity-dependent
//! hydrodynamic coefficient b0.
//!
//! Everything inside is SI (m, s, kg, Pa, m/s); units appear only where files and
//! flags are read and reports are printed ([`units`]).
//!
//! ```
//! use penfit::{A0Law, Projectile, Scene, PreparedScene, TargetLibrary, nose::{Nose, Flat}, b0::LawLibrary};
//! let target = TargetLibrary::shipped().get("aluminium-1").unwrap().clone();
//! let law = LawLibrary::shipped().resolve("quartic", Some("aluminium-1")).unwrap();
//! let projectile = Projectile::new(3.6e-3, 6.4e-3, Nose::Flat(Flat), 0.0).unwrap();
//! let scene = PreparedScene::new(Scene::new(target, projectile, vec![1000.0], law, A0Law::Bishop)).unwrap();
//! let p = scene.predict(1000.0).unwrap();
//! // Shaw (2012) Table 3, aluminium-1 at 1.0 km/s: 20.9 mm (docs/physics.md, what the model reproduces).
//! assert!((p.result.stop.depth().unwrap() * 1e3 - 20.9).abs() < 0.15);
//! ```

#![warn(missing_docs)]
pub mod b0;
pub mod cavity;
pub mod data;
pub mod error;
pub mod fit;
pub mod io;
pub mod mc;
pub mod nose;
pub mod numerics;
pub mod projectile;
pub mod report;
pub mod scene;
pub mod scene_spec;
pub mod solver;
pub mod sph;
pub mod target;
pub mod threads;
pub mod tolerance;
pub mod units;
pub mod warning;

pub use cavity::A0Law;
pub use error::{Error, ParamError, ParseError, ParseKind, PhysicsError};
pub use projectile::Projectile;
pub use scene::{Prediction, PreparedScene, Scene};
pub use solver::{Final, History, Motion, Solver, SolverChoice, Stop};
pub use target::{Target, TargetLibrary};
pub use warning::Warning;
