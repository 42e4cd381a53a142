//! Lf and tf by quadrature over velocity (docs/physics.md, motion):
//! ```text
//! Lf = Integral_0^v0 m v dv / F(v),   tf = Integral_0^v0 m dv / F(v)
//! ```
//! exact for any law F(v) > 0, in particular b0 set by the instantaneous speed.

use super::{Final, Motion, Solver, Stop};
use crate::error::PhysicsError;
use crate::numerics::integrate;
use crate::tolerance::QUADRATURE_MAX_INTERVALS;

pub(super) fn final_state(motion: &Motion, rel_tol: f64) -> Result<Final, PhysicsError> {
    let (m, v0) = (motion.mass(), motion.impact_velocity());
    let done = |stop, rel_error, evaluations| Final {
        stop,
        solver: Solver::Quadrature,
        rel_error,
        evaluations,
    };
    if v0 == 0.0 {
        return Ok(done(Stop::At { depth: 0.0, time: 0.0 }, 0.0, 0));
    }
    if motion.strength_force() == 0.0 {
        // Integral of dv / (k v^2) diverges at v = 0: it never stops.
        return Ok(done(Stop::Never, 0.0, 0));
    }
    let depth = integrate(|v| v / motion.force(v), 0.0, v0, 0.0, rel_tol, QUADRATURE_MAX_INTERVALS)?;
    let time = integrate(
        |v| 1.0 / motion.force(v),
        0.0,
        v0,
        0.0,
        rel_tol,
        QUADRATURE_MAX_INTERVALS,
    )?;
    let rel_error = (depth.error / depth.value).max(time.error / time.value);
    Ok(done(
        Stop::At {
            depth: m * depth.value,
            time: m * time.value,
        },
        rel_error,
        depth.evaluations + time.evaluations,
    ))
}
