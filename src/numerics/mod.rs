//! Numerical building blocks: stable special functions, adaptive quadrature and an
//! error-controlled ODE integrator. Physics-free; the solvers in `crate::solver` use them.

mod dopri5;
pub mod fastmath;
mod gauss_kronrod;
mod ln_table;
pub mod special;

pub use dopri5::{Dopri5, Dopri5Error, Dopri5Options, Dopri5Segment, Dopri5Solution};
pub use gauss_kronrod::{integrate, Integral, QuadratureError};
