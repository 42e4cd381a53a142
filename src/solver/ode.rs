//! Time histories by Dormand-Prince 5(4) integration of
//! `dL/dt = v, dv/dt = -F(v)/m` until v = 0 (located on the dense output).
//!
//! The state is scaled by v0 and the time scale T = m v0 / F(v0) (the shortest
//! time in which the largest force could stop the projectile) so that both
//! components are of order one and one tolerance serves both. F(v) is continued
//! smoothly past v = 0 so the event is located without a kink.

use super::{sample_times, Final, History, Motion, Solver, Stop};
use crate::error::PhysicsError;
use crate::numerics::{Dopri5, Dopri5Options, Dopri5Solution};

struct Scaled {
    solution: Dopri5Solution<2>,
    time_scale: f64,
    length_scale: f64,
}

fn integrate(motion: &Motion, rel_tol: f64, t_end: Option<f64>) -> Result<Scaled, PhysicsError> {
    let (m, v0) = (motion.mass(), motion.impact_velocity());
    let time_scale = m * v0 / motion.force(v0);
    let length_scale = v0 * time_scale;
    // tf <= m v0 / F0: the force is never below F0.
    let bound = if motion.strength_force() > 0.0 {
        1.01 * m * v0 / motion.strength_force()
    } else {
        f64::INFINITY
    };
    let t_max = t_end.map_or(bound, |t| t.min(bound)) / time_scale;
    let options = Dopri5Options {
        rel_tol,
        abs_tol: rel_tol,
        ..Default::default()
    };
    let rhs = |_t: f64, y: &[f64; 2]| [y[1], -motion.force(v0 * y[1]) * time_scale / (m * v0)];
    let solution = Dopri5::new(options).integrate(rhs, 0.0, [0.0, 1.0], t_max, |y| y[1])?;
    Ok(Scaled {
        solution,
        time_scale,
        length_scale,
    })
}

pub(super) fn final_state(motion: &Motion, rel_tol: f64) -> Result<Final, PhysicsError> {
    let done = |stop, rel_error, evaluations| Final {
        stop,
        solver: Solver::Ode,
        rel_error,
        evaluations,
    };
    if motion.impact_velocity() == 0.0 {
        return Ok(done(Stop::At { depth: 0.0, time: 0.0 }, 0.0, 0));
    }
    if motion.strength_force() == 0.0 {
        return Ok(done(Stop::Never, 0.0, 0));
    }
    let s = integrate(motion, rel_tol, None)?;
    let sol = &s.solution;
    let depth = sol.y_end[0];
    let rel_error = (sol.local_error_sum[0] / depth).max(sol.local_error_sum[1]);
    Ok(done(
        Stop::At {
            depth: depth * s.length_scale,
            time: sol.t_end * s.time_scale,
        },
        rel_error.max(f64::EPSILON),
        sol.evaluations,
    ))
}

pub(super) fn history(
    motion: &Motion,
    samples: usize,
    t_end: Option<f64>,
    rel_tol: f64,
) -> Result<History, PhysicsError> {
    let (m, v0) = (motion.mass(), motion.impact_velocity());
    if motion.strength_force() == 0.0 && t_end.is_none() {
        return Err(PhysicsError::NeedsEndTime);
    }
    let mut h = History {
        time: Vec::with_capacity(samples),
        depth: Vec::with_capacity(samples),
        velocity: Vec::with_capacity(samples),
        deceleration: Vec::with_capacity(samples),
        solver: Solver::Ode,
        rel_error: 0.0,
    };
    if v0 == 0.0 {
        for _ in 0..samples {
            h.time.push(0.0);
            h.depth.push(0.0);
            h.velocity.push(0.0);
            h.deceleration.push(motion.force(0.0) / m);
        }
        return Ok(h);
    }
    let s = integrate(motion, rel_tol, t_end)?;
    let sol = &s.solution;
    for t in sample_times(samples, sol.t_end) {
        let [l, v] = sol.at(t);
        let v = (v * v0).max(0.0);
        h.time.push(t * s.time_scale);
        h.depth.push(l * s.length_scale);
        h.velocity.push(v);
        h.deceleration.push(motion.force(v) / m);
    }
    h.rel_error = (sol.local_error_sum[0] / sol.y_end[0].max(f64::MIN_POSITIVE)).max(f64::EPSILON);
    Ok(h)
}
