//! The numerical settings of a simulation: viscosity, artificial stress,
//! geometry, axial form and time integrator.

use crate::sph::SphError;

/// Numerical settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Monaghan viscosity's linear coefficient.
    pub alpha: f64,
    /// Its quadratic coefficient.
    pub beta: f64,
    /// Artificial-stress coefficient (Gray et al. 2001 use 0.3); 0 for none.
    pub artificial_stress: f64,
    /// Density diffusion's coefficient delta (Molteni and Colagrossi 2009, the
    /// delta-SPH term), in [0, 1]; 0 (the default) for none. It adds
    /// `delta h c0 sum_j 2 (rho_j - rho_i) (x_ij . grad_i W_ij)/|x_ij|^2 V_j` to
    /// the continuity equation: the SPH Laplacian of the density, so a
    /// particle's density cannot wander far from its neighbours' where the
    /// solid has flowed. Uniform density feels nothing; ghosts carry their
    /// source's density, so the axis, the projectile and a free surface see
    /// no flux. Antisymmetric in the pair, it conserves sum V rho. c0 is the
    /// bulk sound speed sqrt(K/rho0); 0.1 is the usual delta.
    ///
    /// An experiment's switch, not a validated setting: in a held flat punch
    /// (docs/sph.md) delta = 0.1 cuts the density's noise under the face
    /// tenfold but leaves the held stress's creep unchanged, and with the
    /// artificial stress at 0.15 the driven punch loses a finite state.
    pub density_diffusion: f64,
    /// Courant number of the step, dt = cfl h / max(c + |v|).
    pub cfl: f64,
    /// Worker threads.
    pub threads: usize,
    /// Periodic in y with this (lower edge, period) in m: particles within the
    /// kernel's support of one edge see ghost copies of those at the other. For
    /// plane-wave tests; None for free edges.
    pub periodic_y: Option<(f64, f64)>,
    /// Plane strain or axisymmetry.
    pub geometry: Geometry,
    /// The axisymmetric momentum equation's axial row (ignored in plane strain).
    pub axial_form: AxialForm,
    /// The time integrator: how many rate evaluations a step costs.
    pub integrator: Integrator,
    /// Shaw and Reid's (2009) acceleration correction, as a fraction kappa in
    /// [0, 1]; 0 (the default) for none. The viscosity's acceleration keeps its
    /// particle-scale part, which is what damps the noise behind a shock, and
    /// loses kappa times its kernel average, the smooth part that only takes
    /// kinetic energy out of the physical motion; the internal energy gives up
    /// the heat that part would have made, so the total is still conserved.
    pub acceleration_correction: f64,
}

impl Settings {
    /// Whether the axial row is the ring-symmetric one: axisymmetry with
    /// [`AxialForm::RingSymmetric`] (plane strain has no axial row to change).
    pub(super) fn ring_symmetric(&self) -> bool {
        self.geometry == Geometry::Axisymmetric && self.axial_form == AxialForm::RingSymmetric
    }

    /// Checks the Courant number and the viscosity's coefficients.
    ///
    /// # Errors
    /// [`SphError::Setting`] naming the bad one and its domain.
    pub fn validate(&self) -> Result<(), SphError> {
        let checks: [(&'static str, &'static str, f64, bool, &'static str); 6] = [
            (
                "cfl",
                "CFL number",
                self.cfl,
                self.cfl > 0.0 && self.cfl <= 1.0,
                "a value in (0, 1]",
            ),
            (
                "alpha",
                "artificial viscosity alpha",
                self.alpha,
                self.alpha >= 0.0 && self.alpha.is_finite(),
                "a finite value >= 0",
            ),
            (
                "beta",
                "artificial viscosity beta",
                self.beta,
                self.beta >= 0.0 && self.beta.is_finite(),
                "a finite value >= 0",
            ),
            (
                "artificial_stress",
                "artificial stress coefficient",
                self.artificial_stress,
                self.artificial_stress >= 0.0 && self.artificial_stress.is_finite(),
                "a finite value >= 0 (0 for none; Gray et al. use 0.3)",
            ),
            (
                "density_diffusion",
                "density diffusion delta",
                self.density_diffusion,
                (0.0..=1.0).contains(&self.density_diffusion),
                "a value in [0, 1] (0 for none; 0.1 is usual)",
            ),
            (
                "acceleration_correction",
                "acceleration correction",
                self.acceleration_correction,
                (0.0..=1.0).contains(&self.acceleration_correction),
                "a fraction in [0, 1] (0 for none, 1 for Shaw and Reid's full correction)",
            ),
        ];
        match checks.into_iter().find(|c| !c.3) {
            Some((field, what, value, _, expected)) => Err(SphError::Setting {
                field,
                what,
                value,
                expected,
            }),
            None => Ok(()),
        }
    }
}

/// The geometry of the 2D model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Geometry {
    /// x, y in a plane; masses per metre of depth.
    #[default]
    PlaneStrain,
    /// x = r >= 0, y = z about the axis r = 0; masses of whole rings.
    Axisymmetric,
}

/// How the axisymmetric momentum equation's axial row is discretised: the
/// choice decides whether a pair's axial forces balance, and so whether the
/// energy equation's pair work is the same in every frame moving along the
/// axis (docs/sph.md, Options that are not the default).
///
/// The radial row is the same in both: planar pair forces with the planar
/// masses m_j = M_j/(2 pi r_j) and the hoop source (sigma_rr - sigma_tt)/(rho r).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AxialForm {
    /// Petschek and Libersky's (1993) form, the default: the planar pair
    /// force sum_j m_j (sigma_i/rho_i^2 + sigma_j/rho_j^2) . grad W with the
    /// planar masses, plus the hoop source sigma_rz/(rho r). Exact for a linear
    /// stress at every ring (within 1% at the innermost, the operator test),
    /// but the pair's axial forces M_i m_j and M_j m_i differ off a ring, so
    /// the pair sum moves axial momentum, and the energy's exact partner (the
    /// work weighted by r_j/r_i) is not invariant under an axial boost: next
    /// to the axis, under a flat face at 2.5 km/s, it drained the particle
    /// riding the face's centre to -57 MJ/kg, and that particle's state then
    /// set the step (docs/sph.md, Options that are not the default).
    #[default]
    HoopSource,
    /// The ring-mass symmetric form: the axial force on i from j is
    /// (M_j/2 pi)(B_i/r_i + B_j/r_j) . grad W, with B = sigma/rho^2 plus the
    /// artificial terms (the viscosity's Pi times the mean of 1/r_i and
    /// 1/r_j), and no hoop source; j feels -(M_i/2 pi) times the same, so
    /// each pair conserves axial momentum exactly and its work, split half and
    /// half with v_zi - v_zj, is the same in any frame moving along the axis.
    /// It is sum_j V_j grad W of the stress times r, over r: a linear sigma_zz
    /// is exact at every ring, but sigma_rz = k r gives 0.73 of its force
    /// 2k/rho at the innermost ring and 0.98 at the next (the operator test):
    /// for that field an axis mirror's pair has two shear halves that cancel,
    /// so those rings sum only their real neighbours' part of
    /// sum_j V_j r_j dW/dr (0.7305 and 0.9831 of the interior's 1.0105).
    RingSymmetric,
}

/// How a step advances the state. Both are second order with a CFL-limited
/// step and find the neighbours once per step; they differ in how many times
/// a step evaluates the rates (the pair sums, about two thirds of a step's
/// time in a `paper` shot: `perf`, docs/sph.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// The midpoint predictor-corrector, [`Settings`]' default (a
    /// penetration shot's is [`Integrator::Verlet`],
    /// `penetration::DEFAULT_INTEGRATOR`): the rates at the step's start take
    /// the state half a step on, the rates there take it the whole step. Two
    /// evaluations per step.
    #[default]
    Midpoint,
    /// Velocity Verlet for the motion, x + dt v + dt^2 a_n / 2 and
    /// v + dt (a_n + a_n+1)/2, with the trapezoidal (Heun) corrector for the
    /// density, energy and deviator: their rates at the step's start, a_n
    /// among them, are those evaluated at the end of the step before (at its
    /// predicted state: the positions exact, the rest advanced by the start's
    /// rates), so a step costs one evaluation. Per step the energy it books
    /// differs from the kinetic energy it changes by dt^2 (a_n+1 - a_n)^2 / 8
    /// per unit mass, fourth order. A change to the punch between steps (a new
    /// drive speed) makes it evaluate the start again; a change to the
    /// particles between steps is not seen by the carried rates. Validated
    /// on the Table 3 shots at CFL 0.4 (within 0.34% of the midpoint rule);
    /// a limit: a coarse curved-nose shot without a tension cutoff, torn and
    /// ringing, lost 4.5% of its energy where the midpoint rule lost 0.8%
    /// (docs/sph.md, The model).
    Verlet,
}

impl Integrator {
    /// Its name in reports and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Midpoint => "midpoint",
            Integrator::Verlet => "verlet",
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            alpha: 1.0,
            beta: 2.0,
            artificial_stress: 0.3,
            density_diffusion: 0.0,
            cfl: 0.3,
            threads: crate::threads::available(),
            periodic_y: None,
            geometry: Geometry::PlaneStrain,
            axial_form: AxialForm::HoopSource,
            integrator: Integrator::Midpoint,
            acceleration_correction: 0.0,
        }
    }
}
