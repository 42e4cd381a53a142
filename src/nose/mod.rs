//! Nose shapes and their factors kA, kB.
//!
//! Integrated over the nose, the local stress sigma_n = A0*Y0 + b0*rho_t*(v.n)^2
//! with Coulomb friction mu along the surface gives F = (pi D0^2/4)(kA A0 Y0 +
//! kB b0 rho_t v^2) with (Shaw 2012 section 4; docs/physics.md, nose factors)
//!
//! ```text
//! kA = (1/(pi a^2)) Integral (1 + mu tan(theta)) 2 pi r dr
//! kB = (1/(pi a^2)) Integral cos(theta)^2 (1 + mu tan(theta)) 2 pi r dr
//! ```
//!
//! where theta(r) is the angle between the outward normal and the axis. Each shape
//! has its own file; closed forms are used where they exist and adaptive
//! quadrature along a parametric profile otherwise.

mod cone;
mod curve;
mod flat;
mod hemisphere;
mod ogive;
mod profile;

pub use cone::Cone;
pub use curve::{integrate_curve, NoseCurve};
pub use flat::Flat;
pub use hemisphere::Hemisphere;
pub use ogive::{Ogive, CLOSED_FORM_MAX_CRH};
pub use profile::{Interpolation, Profile, ProfileError};

use crate::error::{non_negative, ParamError, ParseError, ParseKind, PhysicsError};

/// How a pair of nose factors was computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoseMethod {
    /// An exact closed form.
    ClosedForm,
    /// Exact integration over straight segments.
    ExactSegments,
    /// Adaptive Gauss-Kronrod quadrature along a smooth profile.
    Quadrature,
}

impl NoseMethod {
    /// Lower-case name, as printed.
    pub fn label(self) -> &'static str {
        match self {
            NoseMethod::ClosedForm => "closed form",
            NoseMethod::ExactSegments => "exact segments",
            NoseMethod::Quadrature => "quadrature",
        }
    }
}

/// The nose factors for one shape and friction coefficient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoseFactors {
    /// Factor on the quasi-static stress A0*Y0.
    pub ka: f64,
    /// Factor on the dynamic stress b0*rho_t*v^2.
    pub kb: f64,
    /// How they were computed.
    pub method: NoseMethod,
    /// Estimated absolute error of each factor.
    pub error: f64,
}

/// An axisymmetric nose.
#[derive(Debug, Clone, PartialEq)]
pub enum Nose {
    /// Flat face.
    Flat(Flat),
    /// Hemisphere of the shank's radius.
    Hemisphere(Hemisphere),
    /// Cone of a given half-angle.
    Cone(Cone),
    /// Tangent ogive of a given calibre-radius-head.
    Ogive(Ogive),
    /// Any profile given as points.
    Profile(Profile),
}

impl Nose {
    /// kA and kB for Coulomb friction `mu` (>= 0).
    ///
    /// # Errors
    /// [`PhysicsError`] if mu is negative or not finite, or a profile's quadrature fails.
    pub fn factors(&self, mu: f64) -> Result<NoseFactors, PhysicsError> {
        non_negative("friction coefficient mu", mu)?;
        match self {
            Nose::Flat(n) => Ok(n.factors(mu)),
            Nose::Hemisphere(n) => Ok(n.factors(mu)),
            Nose::Cone(n) => Ok(n.factors(mu)),
            Nose::Ogive(n) => Ok(n.factors(mu)),
            Nose::Profile(n) => n.factors(mu),
        }
    }

    /// A short description, e.g. "cone 18.352 deg".
    pub fn describe(&self) -> String {
        match self {
            Nose::Flat(_) => "flat".into(),
            Nose::Hemisphere(_) => "hemisphere".into(),
            Nose::Cone(c) => format!("cone {} deg", c.half_angle().to_degrees()),
            Nose::Ogive(o) => format!("ogive CRH {}", o.crh()),
            Nose::Profile(p) => format!("profile of {} points ({})", p.points().len(), p.interpolation().label()),
        }
    }

    /// Parses `flat`, `hemisphere` (or `spherical`), `cone:18.352deg` (or `cone:0.32rad`),
    /// `ogive:3` (CRH), or `ogive-radius:21.3mm` (needs the shank diameter in m).
    /// Profiles are read from files elsewhere.
    ///
    /// # Errors
    /// [`ParseError`] listing the accepted forms.
    pub fn parse(text: &str, diameter: f64) -> Result<Nose, ParseError> {
        let t = text.trim();
        let (kind, arg) = t.split_once(':').map_or((t, None), |(k, a)| (k, Some(a)));
        let refuse = |message: String| ParseError::new(ParseKind::Nose, message);
        let need =
            |what: &str| arg.ok_or_else(|| refuse(format!("nose '{t}' needs {what}, e.g. '{kind}:{}'", example(kind))));
        let param = |e: ParamError| refuse(e.to_string());
        match kind.to_ascii_lowercase().as_str() {
            "flat" => Ok(Nose::Flat(Flat)),
            "hemisphere" | "hemispherical" | "spherical" => Ok(Nose::Hemisphere(Hemisphere)),
            "cone" | "conical" => {
                let text = need("a half-angle")?;
                let angle = crate::units::parse_quantity(text, crate::units::Quantity::Angle)?;
                // Said in the unit given: "got 100deg", not its radians.
                Cone::new(angle)
                    .map(Nose::Cone)
                    .map_err(|_| refuse(format!("cone half-angle must be above 0 and at most 90deg, got {}", text.trim())))
            }
            "ogive" | "ogival" => {
                let a = need("a calibre-radius-head")?;
                let crh: f64 = a.trim().parse().map_err(|_| refuse(format!("ogive CRH '{a}' is not a number")))?;
                Ogive::new(crh).map(Nose::Ogive).map_err(param)
            }
            "ogive-radius" => {
                let s = crate::units::parse_quantity(need("an ogive radius")?, crate::units::Quantity::Length)?;
                Ogive::from_radius(s, diameter).map(Nose::Ogive).map_err(param)
            }
            _ => Err(refuse(format!(
                "unknown nose '{t}'; use flat, hemisphere, cone:<half-angle>deg, ogive:<CRH>, ogive-radius:<s>mm or a profile file"
            ))),
        }
    }
}

fn example(kind: &str) -> &'static str {
    match kind {
        "cone" | "conical" => "18.352deg",
        "ogive-radius" => "21.3mm",
        _ => "3",
    }
}
