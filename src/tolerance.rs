//! Every numerical tolerance of penfit, in one place, each with the reason for its value.
//!
//! The library's defaults and the test suite's acceptance limits both live here, so
//! a tolerance is changed once and the tests follow.

/// Relative error claimed for a closed-form evaluation: a handful of roundings
/// (ln_1p, atan, two divisions), each good to half an ulp.
pub const CLOSED_FORM_REL: f64 = 8.0 * f64::EPSILON;

/// Default relative tolerance of the Lf and tf quadrature: 1e-10 is far below any
/// measurement (depths are known to 0.5 mm in 100 mm) yet costs only a few dozen
/// force evaluations.
pub const QUADRATURE_DEFAULT_REL: f64 = 1e-10;

/// Interval budget of the adaptive quadrature (15 evaluations each).
pub const QUADRATURE_MAX_INTERVALS: usize = 2000;

/// Default per-step relative tolerance of the ODE integrator. The global error of
/// DOPRI5 is typically 1-10 times the per-step tolerance over a penetration.
pub const ODE_DEFAULT_REL: f64 = 1e-11;

/// Relative tolerance of the nose-factor quadrature over a profile.
pub const NOSE_QUADRATURE_REL: f64 = 1e-13;

/// v0/c above which the rigid-projectile assumption is doubtful (docs/physics.md, motion).
pub const RIGID_LIMIT_V_OVER_C: f64 = 0.4;

/// Acceptance limits used by the test suite, with their sources.
pub mod accept {
    /// Table 2: A0*Y0 against the paper's cavity-expansion column, relative.
    pub const TABLE2_STRESS_REL: f64 = 0.01;
    /// Tables 3-4, 6, 8 against docs/physics.md, what the model reproduces (rounded to 0.1 there): mm.
    pub const REPRODUCED_DEPTH_MM: f64 = 0.15;
    /// Table 4 against docs/physics.md, what the model reproduces: us.
    pub const REPRODUCED_TIME_US: f64 = 0.15;
    /// Table 7 (cone, with the sin^2 correction) against docs/physics.md: mm.
    pub const CONE_DEPTH_MM: f64 = 0.5;
    /// Masri-Durban Lf against docs/physics.md: mm.
    pub const MASRI_DURBAN_DEPTH_MM: f64 = 0.2;
    /// Table 3 against the paper's printed model column: 3% or 1.2 mm.
    pub const PRINTED_DEPTH_REL: f64 = 0.03;
    /// See `PRINTED_DEPTH_REL`.
    pub const PRINTED_DEPTH_MM: f64 = 1.2;
    /// Table 4 against the printed model column (the print strays by up to 4.9%).
    pub const PRINTED_TIME_REL: f64 = 0.05;
    /// Tables 6 and 8 against the printed model column: 1.5 mm or 2.5%.
    pub const PRINTED_NOSE_DEPTH_MM: f64 = 1.5;
    /// See `PRINTED_NOSE_DEPTH_MM`.
    pub const PRINTED_NOSE_DEPTH_REL: f64 = 0.025;
    /// Masri-Durban against the printed column: 6% or 1 mm.
    pub const PRINTED_MD_DEPTH_REL: f64 = 0.06;
    /// See `PRINTED_MD_DEPTH_REL`.
    pub const PRINTED_MD_DEPTH_MM: f64 = 1.0;
    /// Nose closed forms against the profile quadrature of the same shape.
    pub const NOSE_CLOSED_VS_QUADRATURE_REL: f64 = 1e-9;
    /// Closed-form motion against the ODE and the quadrature.
    pub const SOLVERS_AGREE_REL: f64 = 1e-8;
}
