//! The motion of a rigid projectile under F(v) = F0 + k(v) v^2, and the solvers.
//!
//! `m dv/dt = -F(v)`, `dL/dt = v`, v(0) = v0, L(0) = 0 (docs/physics.md, motion).
//! The cheapest solver that is exact for the scene runs:
//! - [`Solver::ClosedForm`] when k is constant during the shot (b0 set by v0);
//! - [`Solver::Quadrature`] of Lf and tf when k depends on the instantaneous v;
//! - [`Solver::Ode`] for time histories when k depends on the instantaneous v.
//!
//! The user may force another; every result says which ran and its error estimate.

mod closed_form;
mod motion;
mod ode;
mod quadrature;
mod sensitivity;

pub use closed_form::{closed_form_depth, closed_form_state, closed_form_stop, ClosedFormMotion, DepthKernel};
pub use motion::{Inertia, Motion};
pub use sensitivity::{Rows, Sensitivity};

use std::fmt;
use std::str::FromStr;

use crate::error::PhysicsError;

/// A method of computing the motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Solver {
    /// v(t), L(t), tf and Lf in closed form.
    ClosedForm,
    /// Adaptive Gauss-Kronrod quadrature of tf and Lf over v.
    Quadrature,
    /// Dormand-Prince 5(4) integration in time.
    Ode,
}

impl Solver {
    /// Name as printed and parsed.
    pub fn label(self) -> &'static str {
        match self {
            Solver::ClosedForm => "closed-form",
            Solver::Quadrature => "quadrature",
            Solver::Ode => "ode",
        }
    }
}

impl fmt::Display for Solver {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

/// Which solver to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SolverChoice {
    /// The cheapest exact one for the law.
    #[default]
    Auto,
    /// This one (an error if it cannot treat the law).
    Force(Solver),
}

impl FromStr for SolverChoice {
    type Err = crate::error::ParseError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(SolverChoice::Auto),
            "closed-form" | "closed" | "closed_form" => Ok(SolverChoice::Force(Solver::ClosedForm)),
            "quadrature" | "quad" => Ok(SolverChoice::Force(Solver::Quadrature)),
            "ode" => Ok(SolverChoice::Force(Solver::Ode)),
            _ => Err(crate::error::ParseError::new(
                crate::error::ParseKind::Solver,
                format!("solver '{s}' is not one of auto, closed-form, quadrature, ode"),
            )),
        }
    }
}

/// How the penetration ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// The projectile stops at depth Lf (m) at time tf (s).
    At {
        /// Final depth Lf (m).
        depth: f64,
        /// Stop time tf (s).
        time: f64,
    },
    /// With no strength term the velocity only decays (v = v0/(1 + beta v0 t)):
    /// it never stops and the depth grows without bound.
    Never,
}

impl Stop {
    /// Lf (m), if it stops.
    pub fn depth(&self) -> Option<f64> {
        match self {
            Stop::At { depth, .. } => Some(*depth),
            Stop::Never => None,
        }
    }
    /// tf (s), if it stops.
    pub fn time(&self) -> Option<f64> {
        match self {
            Stop::At { time, .. } => Some(*time),
            Stop::Never => None,
        }
    }
}

/// The end of a penetration, with how it was computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Final {
    /// Where and when it stops.
    pub stop: Stop,
    /// Which solver ran.
    pub solver: Solver,
    /// Estimated relative error of Lf and tf (the larger).
    pub rel_error: f64,
    /// Force evaluations used (0 for the closed form).
    pub evaluations: usize,
}

/// A time history of one penetration, in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct History {
    /// Time (s).
    pub time: Vec<f64>,
    /// Depth (m).
    pub depth: Vec<f64>,
    /// Velocity (m/s).
    pub velocity: Vec<f64>,
    /// Deceleration F(v)/m (m/s^2).
    pub deceleration: Vec<f64>,
    /// Which solver ran.
    pub solver: Solver,
    /// Estimated relative error of the depths.
    pub rel_error: f64,
}

impl Motion {
    /// The solver `choice` resolves to for the final state.
    ///
    /// # Errors
    /// [`PhysicsError::SolverUnsuitable`] if the closed form is forced on a law
    /// whose b0 changes during the shot.
    pub fn final_solver(&self, choice: SolverChoice) -> Result<Solver, PhysicsError> {
        match (choice, self.inertia()) {
            (SolverChoice::Auto, Inertia::Constant(_)) => Ok(Solver::ClosedForm),
            (SolverChoice::Auto, Inertia::Linear { .. }) => Ok(Solver::Quadrature),
            (SolverChoice::Force(Solver::ClosedForm), Inertia::Linear { .. }) => Err(unsuitable_closed_form()),
            (SolverChoice::Force(s), _) => Ok(s),
        }
    }

    /// Final depth Lf (m) and stop time tf (s).
    ///
    /// Closed form (b0 constant in the shot):
    /// ```text
    /// Lf = m v0^2 / (2 F0) * ln(1 + x)/x,    x = k v0^2 / F0
    /// tf = m v0 / F0 * atan(y)/y,            y = v0 sqrt(k / F0)
    /// ```
    /// which equal Shaw's (2012) eqs. 15-16 and stay exact as k -> 0 (no inertial
    /// term). With F0 = 0 the projectile never stops. Otherwise
    /// Lf = Integral_0^v0 m v dv / F(v), tf = Integral_0^v0 m dv / F(v).
    ///
    /// `rel_tol` is the target of the quadrature and the ODE (ignored by the
    /// closed form).
    ///
    /// # Errors
    /// [`PhysicsError`] if the forced solver does not suit the law or the
    /// numerics fail.
    pub fn solve(&self, choice: SolverChoice, rel_tol: f64) -> Result<Final, PhysicsError> {
        match self.final_solver(choice)? {
            Solver::ClosedForm => Ok(closed_form::final_state(self)),
            Solver::Quadrature => quadrature::final_state(self, rel_tol),
            Solver::Ode => ode::final_state(self, rel_tol),
        }
    }

    /// The solver `choice` resolves to for a history.
    ///
    /// # Errors
    /// [`PhysicsError::SolverUnsuitable`] for the closed form on an instantaneous
    /// law, or for quadrature (which gives Lf and tf, not a history).
    pub fn history_solver(&self, choice: SolverChoice) -> Result<Solver, PhysicsError> {
        match (choice, self.inertia()) {
            (SolverChoice::Auto, Inertia::Constant(_)) => Ok(Solver::ClosedForm),
            (SolverChoice::Auto, Inertia::Linear { .. }) => Ok(Solver::Ode),
            (SolverChoice::Force(Solver::ClosedForm), Inertia::Linear { .. }) => Err(unsuitable_closed_form()),
            (SolverChoice::Force(Solver::Quadrature), _) => Err(PhysicsError::SolverUnsuitable {
                solver: "quadrature",
                reason: "it gives Lf and tf, not a time history; use the ode or closed-form solver".into(),
            }),
            (SolverChoice::Force(s), _) => Ok(s),
        }
    }

    /// `samples` equally spaced states from t = 0 to the stop (or to `t_end`, if
    /// given and earlier; a projectile that never stops needs `t_end`).
    ///
    /// # Errors
    /// [`PhysicsError::NeedsEndTime`] for a projectile that never stops without
    /// `t_end`; [`PhysicsError::Param`] for fewer than 2 samples; solver errors.
    pub fn history(
        &self,
        samples: usize,
        t_end: Option<f64>,
        choice: SolverChoice,
        rel_tol: f64,
    ) -> Result<History, PhysicsError> {
        if samples < 2 {
            return Err(
                crate::error::ParamError::new("number of history samples", samples as f64, "at least 2").into(),
            );
        }
        if let Some(t) = t_end {
            crate::error::positive("history end time (s)", t)?;
        }
        // Four columns of f64 and the text a caller writes of each state.
        crate::error::check_memory(
            || format!("a history of {samples} samples"),
            samples as f64 * HISTORY_BYTES_PER_SAMPLE,
        )?;
        match self.history_solver(choice)? {
            Solver::ClosedForm => closed_form::history(self, samples, t_end),
            _ => ode::history(self, samples, t_end, rel_tol),
        }
    }
}

/// Memory one history sample takes: four f64 columns and about 100 bytes of
/// CSV text.
const HISTORY_BYTES_PER_SAMPLE: f64 = 4.0 * 8.0 + 100.0;

fn unsuitable_closed_form() -> PhysicsError {
    PhysicsError::SolverUnsuitable {
        solver: "closed-form",
        reason:
            "b0 changes with the instantaneous velocity in this law (Masri-Durban), so the motion has no closed form; \
                 use quadrature for Lf and tf or ode for histories"
                .into(),
    }
}

/// Equally spaced sample times over [0, t_last].
fn sample_times(samples: usize, t_last: f64) -> impl Iterator<Item = f64> {
    let n = samples - 1;
    (0..=n).map(move |i| if i == n { t_last } else { t_last * i as f64 / n as f64 })
}
