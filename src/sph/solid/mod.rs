//! An SPH solid in plane strain or axisymmetry: particles that
//! carry mass, density, velocity, specific internal energy and the deviatoric
//! stress, advanced by the midpoint predictor-corrector (or, as an option,
//! velocity Verlet with a trapezoidal corrector, [`Integrator`]) with a
//! CFL-limited step.
//!
//! Equations (Libersky and Petschek 1991; Monaghan 1992), for particle i and
//! its neighbours j, with grad_i W_ij = dW/dr (x_i - x_j)/r:
//!
//! ```text
//! drho_i/dt = sum_j m_j (v_i - v_j) . grad_i W_ij
//! dv_i/dt   = sum_j m_j T_ij grad_i W_ij,
//!             T_ij = sigma_i/rho_i^2 + sigma_j/rho_j^2 - Pi_ij I + f_ij^4 (R_i + R_j)
//! de_i/dt   = -1/2 sum_j m_j (v_i - v_j) . T_ij grad_i W_ij
//! ```
//!
//! sigma = -p I + S with p from the [`Eos`](crate::sph::eos::Eos) and S from [`strength::update`](crate::sph::strength::update)
//! (Jaumann rate, radial return). Pi_ij is Monaghan's artificial viscosity
//! (alpha, beta); R is the artificial stress of Gray, Monaghan and Swift
//! (2001) that keeps tensile regions from clumping (f_ij = W(r)/W(dx)). The
//! energy equation is the exact partner of the momentum equation, so the
//! total energy kinetic + internal is conserved up to the time-stepping error;
//! the viscous and plastic dissipation are booked separately.
//!
//! Axisymmetry (x = r, y = z; Petschek and Libersky 1993, Johnson et al. 1996):
//! each particle is a ring of mass M; the planar operators above run with the
//! planar mass M/(2 pi r), and the hoop terms are added as sources,
//!
//! ```text
//! drho/dt += -rho v_r/r,   dv_r/dt += (sigma_rr - sigma_tt)/(rho r),
//! dv_z/dt += sigma_rz/(rho r),   de/dt += sigma_tt v_r/(rho r),
//! ```
//!
//! with the hoop strain rate v_r/r entering the deviator's trace, so the hoop
//! stress S_tt = -(S_rr + S_zz) takes part in the yield test. Mirror ghosts
//! across the axis (v_r and S_rz change sign) complete the kernel there.

mod contact;
mod ghosts;
mod material;
mod pairs;
mod particles;
mod rates;
mod settings;
mod simulation;
mod step;
#[cfg(test)]
mod tests;

pub use contact::Punch;
pub use material::Material;
pub use particles::{Absorb, Energies, Particles};
pub use rates::ArtificialParts;
pub use settings::{AxialForm, Geometry, Integrator, Settings};
pub use simulation::Simulation;
