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
//! sigma = -p I + S with p from the [`Eos`] and S from [`strength::update`]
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

use super::eos::Eos;
use super::kernel::CubicSpline;
use super::neighbours::Neighbours;
use super::nose_surface::NoseSurface;
use super::strength::{self, Deviator};
use super::SphError;

/// An elastic-perfectly-plastic solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// The equation of state.
    pub eos: Eos,
    /// Shear modulus G (Pa).
    pub shear_modulus: f64,
    /// Yield stress Y0 (Pa); infinity for an elastic solid.
    pub yield_stress: f64,
    /// The most tension the equation of state may give (Pa, > 0): the pressure
    /// is floored at minus this, as a hydrocode's spall or "hydro tensile"
    /// limit. Infinity for none (a penetration scene's default is
    /// `penetration::DEFAULT_TENSION_CUTOFF`). Mie-Gruneisen's expansion branch
    /// is unbounded: an axis particle torn to 13% of its density under a flat
    /// face at 2.5 km/s reached -4 TPa and took the run down.
    pub tension_cutoff: f64,
}

impl Material {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`SphError::Parameter`] naming the first bad one.
    pub fn validate(&self) -> Result<(), SphError> {
        self.eos.validate()?;
        if !(self.shear_modulus.is_finite() && self.shear_modulus > 0.0) {
            return Err(SphError::Parameter(format!(
                "shear modulus G = {} Pa: expected a positive modulus",
                self.shear_modulus
            )));
        }
        if self.tension_cutoff.is_nan() || self.tension_cutoff <= 0.0 {
            return Err(SphError::Parameter(format!(
                "tension cutoff = {} Pa: expected a positive pressure (infinity for none)",
                self.tension_cutoff
            )));
        }
        if self.yield_stress.is_nan() || self.yield_stress <= 0.0 {
            return Err(SphError::Parameter(format!(
                "yield stress Y0 = {} Pa: expected a positive stress (infinity for elastic)",
                self.yield_stress
            )));
        }
        Ok(())
    }

    /// The pressure (Pa) at density rho and specific energy e: the equation of
    /// state's, but no more tensile than the cutoff.
    #[inline]
    pub fn pressure(&self, rho: f64, e: f64) -> f64 {
        self.eos.pressure(rho, e).max(-self.tension_cutoff)
    }

    /// The longitudinal (P-wave) speed at density rho and specific energy e,
    /// sqrt(c_bulk^2 + 4G/(3 rho)) (m/s), with the EOS's isentropic bulk speed
    /// at that state, but never below the reference bulk modulus's K/rho (so a
    /// particle in tension does not lengthen the step).
    pub fn wave_speed(&self, rho: f64, e: f64) -> f64 {
        let bulk = self.eos.sound_speed_squared(rho, e).max(self.eos.bulk_modulus() / rho);
        (bulk + 4.0 / 3.0 * self.shear_modulus / rho).sqrt()
    }
}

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
    /// (docs/sph.md) delta = 0.1 cut the density's noise under the face
    /// tenfold but left the held stress's creep as it was, and with the
    /// artificial stress at 0.15 the driven punch lost a finite state.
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
    fn ring_symmetric(&self) -> bool {
        self.geometry == Geometry::Axisymmetric && self.axial_form == AxialForm::RingSymmetric
    }

    /// Checks the Courant number and the viscosity's coefficients.
    ///
    /// # Errors
    /// [`SphError::Parameter`] naming the bad one and its domain.
    pub fn validate(&self) -> Result<(), SphError> {
        if !(self.cfl > 0.0 && self.cfl <= 1.0) {
            return Err(SphError::Parameter(format!(
                "CFL number {}: expected a value in (0, 1]",
                self.cfl
            )));
        }
        for (what, v) in [("alpha", self.alpha), ("beta", self.beta)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SphError::Parameter(format!(
                    "artificial viscosity {what} = {v}: expected a finite value >= 0"
                )));
            }
        }
        if !(self.artificial_stress.is_finite() && self.artificial_stress >= 0.0) {
            return Err(SphError::Parameter(format!(
                "artificial stress coefficient {}: expected a finite value >= 0 (0 for none; Gray et al. use 0.3)",
                self.artificial_stress
            )));
        }
        if !(0.0..=1.0).contains(&self.density_diffusion) {
            return Err(SphError::Parameter(format!(
                "density diffusion delta {}: expected a value in [0, 1] (0 for none; 0.1 is usual)",
                self.density_diffusion
            )));
        }
        if !(0.0..=1.0).contains(&self.acceleration_correction) {
            return Err(SphError::Parameter(format!(
                "acceleration correction {}: expected a fraction in [0, 1] (0 for none, 1 for Shaw and Reid's full correction)",
                self.acceleration_correction
            )));
        }
        Ok(())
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

/// The particles (SI), structure of arrays.
#[derive(Debug, Clone, Default)]
pub struct Particles {
    /// Positions (m).
    pub x: Vec<f64>,
    /// See `x`.
    pub y: Vec<f64>,
    /// Velocities (m/s).
    pub vx: Vec<f64>,
    /// See `vx`.
    pub vy: Vec<f64>,
    /// Masses per metre of depth (kg/m).
    pub mass: Vec<f64>,
    /// Densities (kg/m^3).
    pub rho: Vec<f64>,
    /// Specific internal energy (J/kg).
    pub e: Vec<f64>,
    /// Deviatoric stress (Pa).
    pub s: Vec<Deviator>,
    /// Accumulated plastic strain.
    pub plastic_strain: Vec<f64>,
    /// Particles whose y velocity is held at zero (a symmetry plane or a
    /// uniaxial-strain test).
    pub fix_vy: Vec<bool>,
    /// Particles whose x velocity is held at zero.
    pub fix_vx: Vec<bool>,
    /// Particles on an absorbing (non-reflecting) boundary, and its normal.
    pub absorb: Vec<Absorb>,
}

/// A particle's place on a non-reflecting boundary: none, or a boundary whose
/// outward normal lies along x (r) or y (z).
///
/// The boundary is Lysmer and Kuhlemeyer's (1969) viscous one: dashpots with
/// the impedances rho c_L (normal) and rho c_S (tangential), which absorb a
/// plane wave at normal incidence exactly in the continuum. A boundary
/// particle carries the traction of the layer of thickness dx it stands for,
/// so its acceleration gains -(c_L v_n n + c_S v_t)/dx.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Absorb {
    /// An ordinary particle.
    #[default]
    No,
    /// On a boundary with its normal along x.
    NormalX,
    /// On a boundary with its normal along y.
    NormalY,
}

impl Particles {
    /// A copy of the first `n` particles with room for `extra` more in every
    /// column, so that appending that many ghosts reallocates (and copies)
    /// nothing.
    fn prefix_with_room(&self, n: usize, extra: usize) -> Particles {
        fn col<T: Clone>(v: &[T], n: usize, extra: usize) -> Vec<T> {
            let mut out = Vec::with_capacity(n + extra);
            out.extend_from_slice(&v[..n]);
            out
        }
        Particles {
            x: col(&self.x, n, extra),
            y: col(&self.y, n, extra),
            vx: col(&self.vx, n, extra),
            vy: col(&self.vy, n, extra),
            mass: col(&self.mass, n, extra),
            rho: col(&self.rho, n, extra),
            e: col(&self.e, n, extra),
            s: col(&self.s, n, extra),
            plastic_strain: col(&self.plastic_strain, n, extra),
            fix_vy: col(&self.fix_vy, n, extra),
            fix_vx: col(&self.fix_vx, n, extra),
            absorb: col(&self.absorb, n, extra),
        }
    }

    /// Keeps the first `n` particles (their columns' room stays).
    fn truncate(&mut self, n: usize) {
        self.x.truncate(n);
        self.y.truncate(n);
        self.vx.truncate(n);
        self.vy.truncate(n);
        self.mass.truncate(n);
        self.rho.truncate(n);
        self.e.truncate(n);
        self.s.truncate(n);
        self.plastic_strain.truncate(n);
        self.fix_vy.truncate(n);
        self.fix_vx.truncate(n);
        self.absorb.truncate(n);
    }

    /// Room for `extra` more particles in every column.
    fn reserve(&mut self, extra: usize) {
        self.x.reserve(extra);
        self.y.reserve(extra);
        self.vx.reserve(extra);
        self.vy.reserve(extra);
        self.mass.reserve(extra);
        self.rho.reserve(extra);
        self.e.reserve(extra);
        self.s.reserve(extra);
        self.plastic_strain.reserve(extra);
        self.fix_vy.reserve(extra);
        self.fix_vx.reserve(extra);
        self.absorb.reserve(extra);
    }

    /// Appends a ghost of particle i at state [x, y, vx, vy] with this mass
    /// and deviator; the rest of its state is i's.
    fn push_ghost(&mut self, i: usize, state: [f64; 4], mass: f64, s: [f64; 3]) {
        let [x, y, vx, vy] = state;
        let (rho, e, plastic_strain, fix_vy, fix_vx) = (
            self.rho[i],
            self.e[i],
            self.plastic_strain[i],
            self.fix_vy[i],
            self.fix_vx[i],
        );
        self.x.push(x);
        self.y.push(y);
        self.vx.push(vx);
        self.vy.push(vy);
        self.mass.push(mass);
        self.rho.push(rho);
        self.e.push(e);
        self.s.push(s);
        self.plastic_strain.push(plastic_strain);
        self.fix_vy.push(fix_vy);
        self.fix_vx.push(fix_vx);
        self.absorb.push(Absorb::No);
    }

    /// A rectangle of nx by ny particles of spacing dx (m), lower-left particle
    /// at (x0, y0), at rest at density rho0 with no stress.
    pub fn lattice(nx: usize, ny: usize, dx: f64, x0: f64, y0: f64, rho0: f64) -> Self {
        let n = nx * ny;
        let mut p = Particles {
            mass: vec![rho0 * dx * dx; n],
            rho: vec![rho0; n],
            vx: vec![0.0; n],
            vy: vec![0.0; n],
            e: vec![0.0; n],
            s: vec![[0.0; 3]; n],
            plastic_strain: vec![0.0; n],
            fix_vy: vec![false; n],
            fix_vx: vec![false; n],
            absorb: vec![Absorb::No; n],
            ..Default::default()
        };
        for j in 0..ny {
            for i in 0..nx {
                p.x.push(x0 + i as f64 * dx);
                p.y.push(y0 + j as f64 * dx);
            }
        }
        p
    }

    /// A cylinder of nr rings by nz layers of spacing dx (m) about the axis, ring
    /// centres at r = (i + 1/2) dx, lowest layer at z0, at rest at rho0; each
    /// particle's mass is its whole ring's, rho0 2 pi r dx^2.
    pub fn rings(nr: usize, nz: usize, dx: f64, z0: f64, rho0: f64) -> Self {
        let mut p = Particles::lattice(nr, nz, dx, 0.5 * dx, z0, rho0);
        for i in 0..p.len() {
            p.mass[i] = rho0 * dx * dx * std::f64::consts::TAU * p.x[i];
        }
        p
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// Energies: J per metre of depth in plane strain, J in axisymmetry.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Energies {
    /// Sum of m v^2 / 2.
    pub kinetic: f64,
    /// Sum of m e (strain energy and heat).
    pub internal: f64,
    /// Dissipated by the artificial viscosity so far (included in `internal`).
    pub viscous: f64,
    /// Dissipated by plastic flow so far (included in `internal`).
    pub plastic: f64,
    /// Carried out through the absorbing boundaries so far (gone from the
    /// model: kinetic + internal + absorbed is what is conserved).
    pub absorbed: f64,
    /// Kinetic energy the contact corrections took (a particle put back out
    /// of the projectile shares its normal velocity inelastically), booked
    /// apart so the balance can close; counted for a free punch only.
    pub contact: f64,
}

/// Rates of one particle.
#[derive(Debug, Clone, Copy, Default)]
struct Rates {
    drho: f64,
    ax: f64,
    ay: f64,
    de: f64,
    de_visc: f64,
    grad_v: [[f64; 2]; 2],
    /// Out-of-plane strain rate: 0 in plane strain, v_r/r in axisymmetry.
    d_out: f64,
    /// The part of ay from the punch's wall ghosts.
    ay_wall: f64,
    /// Power per unit mass taken out by an absorbing boundary (W/kg, >= 0).
    absorbed: f64,
}

impl Rates {
    /// The mean of two particles' rates, term by term (the trapezoid of a
    /// Verlet step).
    fn mean(&self, o: &Rates) -> Rates {
        let m = |a: f64, b: f64| 0.5 * (a + b);
        let (g, h) = (&self.grad_v, &o.grad_v);
        let grad_v = [
            [m(g[0][0], h[0][0]), m(g[0][1], h[0][1])],
            [m(g[1][0], h[1][0]), m(g[1][1], h[1][1])],
        ];
        Rates {
            drho: m(self.drho, o.drho),
            ax: m(self.ax, o.ax),
            ay: m(self.ay, o.ay),
            de: m(self.de, o.de),
            de_visc: m(self.de_visc, o.de_visc),
            grad_v,
            d_out: m(self.d_out, o.d_out),
            ay_wall: m(self.ay_wall, o.ay_wall),
            absorbed: m(self.absorbed, o.absorbed),
        }
    }

    /// Adds another particle's partial sums (the hoop and boundary terms are
    /// added afterwards, per particle).
    fn add(&mut self, o: &Rates) {
        self.drho += o.drho;
        self.ax += o.ax;
        self.ay += o.ay;
        self.de += o.de;
        self.de_visc += o.de_visc;
        for a in 0..2 {
            for b in 0..2 {
                self.grad_v[a][b] += o.grad_v[a][b];
            }
        }
        self.ay_wall += o.ay_wall;
    }
}

/// How many interleaved sets of particles the pair sums are split into, each
/// with its own buffer (fixed, so results do not depend on the thread count).
const CHUNKS: usize = 4;

/// A ghost particle: a copy shifted by dy across the periodic edge, the
/// mirror image across the axis, or across the punch's face.
#[derive(Debug, Clone, Copy)]
enum Ghost {
    Shift(f64),
    Mirror,
    Wall,
    /// Mirrored across both the axis and the face: the corner's ghost, without
    /// which a particle on the axis under the face lacks a quadrant of its
    /// neighbours and is squeezed unevenly.
    MirrorWall,
    /// Mirrored across the tangent of a curved nose at the nearest point.
    Nose,
    /// That, mirrored across the axis too.
    NoseMirror,
    /// Mirrored across the shank's side r = R, above a curved nose's shoulder
    /// (material that slid up the nose meets the side there) or above a flat
    /// face's images (the crater wall closes on the shank).
    Side,
}

impl Ghost {
    /// What of the projectile this ghost stands for, if anything (its push is
    /// the reaction on the projectile).
    fn wall(self) -> WallKind {
        match self {
            Ghost::Wall | Ghost::MirrorWall => WallKind::Face,
            Ghost::Nose | Ghost::NoseMirror => WallKind::Nose,
            Ghost::Side => WallKind::Side,
            Ghost::Shift(_) | Ghost::Mirror => WallKind::None,
        }
    }
}

/// What a particle or ghost of the pair sums is to the projectile.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum WallKind {
    /// Not the projectile: a particle, or an axis or periodic ghost.
    None,
    /// A flat face's image.
    Face,
    /// A curved nose's image, across its tangent at the nearest point.
    Nose,
    /// The shank's side's image, across r = R.
    Side,
}

/// What each particle (the first `n`, none) and each ghost of `map` (in its
/// order, after them) is to the projectile: the table the pair sums read.
fn wall_kinds(n: usize, map: &[(usize, Ghost)]) -> Vec<WallKind> {
    std::iter::repeat_n(WallKind::None, n)
        .chain(map.iter().map(|(_, g)| g.wall()))
        .collect()
}

/// The deviator (S_rr, S_zz, S_rz) mirrored across the plane of unit normal n
/// in (r, z): Q S Q with Q = I - 2 n n^T (the hoop part is unchanged, as the
/// in-plane trace is). For n = (0, 1) it is (S_rr, S_zz, -S_rz).
fn mirror_stress(s: [f64; 3], n: [f64; 2]) -> [f64; 3] {
    let (a, b, c) = (s[0], s[1], s[2]);
    let (q11, q12, q22) = (1.0 - 2.0 * n[0] * n[0], -2.0 * n[0] * n[1], 1.0 - 2.0 * n[1] * n[1]);
    // S Q, then Q (S Q).
    let (m11, m12, m21, m22) = (
        a * q11 + c * q12,
        a * q12 + c * q22,
        c * q11 + b * q12,
        c * q12 + b * q22,
    );
    [q11 * m11 + q12 * m21, q12 * m12 + q22 * m22, q11 * m12 + q12 * m22]
}

/// A rigid punch (the projectile) moving along y, in contact through mirror
/// ghosts of the particles beneath its nose: they push back when compressed,
/// let go when the material moves away (no sticking), and keep particles from
/// passing the surface. No friction. The nose is a flat face unless the
/// simulation has a [`NoseSurface`]; then `face` is the height of its tip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Punch {
    /// Mass (kg).
    pub mass: f64,
    /// Radius (m).
    pub radius: f64,
    /// Height of the face (m).
    pub face: f64,
    /// Velocity along y (m/s; negative moves down into a target below).
    pub velocity: f64,
    /// Its deceleration over the last step (m/s^2, positive when slowing a
    /// downward punch).
    pub deceleration: f64,
    /// The particles' push on it over the last step (N, along +y): with an
    /// infinite mass the punch is driven at constant velocity and this is the
    /// force needed to drive it.
    pub force: f64,
}

/// A state ready for rate evaluations ([`Simulation::evaluation`]).
struct Evaluation {
    /// The particles' count; `ext` holds them first, then their ghosts.
    n: usize,
    ext: Particles,
    nb: Neighbours,
    map: Vec<(usize, Ghost)>,
    walls: Vec<WallKind>,
    /// The punch's face height and velocity (m, m/s); zeros without one.
    punch: (f64, f64),
}

/// What the artificial terms do in one state ([`Simulation::artificial_parts`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ArtificialParts {
    /// The whole force on the punch in this state (N, along +y; 0 without one).
    pub force: f64,
    /// The power of the artificial stress's forces on the particles' motion
    /// (W; per metre of depth in plane strain), which the pair form of the
    /// energy equation takes from the internal energy (0 without it).
    pub stress_power: f64,
    /// The artificial stress's part of the force on the punch (N, along +y;
    /// 0 without a punch or an artificial stress).
    pub stress_force: f64,
    /// The artificial viscosity's part of the force on the punch (N, along
    /// +y; 0 without a punch or a viscosity).
    pub viscous_force: f64,
}

/// What the pair loop needs of each particle, computed once per evaluation,
/// its position, velocity and density included: a partner's whole state is
/// one record (two cache lines), read with one bounds check, not seven.
#[derive(Debug, Clone, Copy)]
#[repr(align(64))]
struct Pre {
    /// Position (m), velocity (m/s) and density (kg/m^3), copied from the particles.
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
    rho: f64,
    /// Pressure (Pa).
    p: f64,
    s: [f64; 3],
    r: [f64; 3],
    c: f64,
    mu: f64,
    vol: f64,
    /// 1/|r| in axisymmetry (the pair work's r_j/r_i without a division per pair).
    inv_r: f64,
    /// The ring's mass over 2 pi, M/(2 pi) (kg/rad), for the ring-symmetric axial row.
    ring: f64,
}

/// Monaghan's (2000) artificial stress for stress sigma = (xx, yy, xy) (Pa)
/// at density rho, divided by rho^2: -eps sigma_k/rho^2 on each tensile
/// principal stress sigma_k, rotated back to x-y.
///
/// The principal axes come without trigonometry: with the principal angle
/// theta = atan2(2 sxy, sxx - syy)/2, cos 2 theta = d/R and sin 2 theta = sxy/R
/// (d = (sxx - syy)/2, R = |(d, sxy)|); theta = 0 when the stress is isotropic.
fn artificial_stress(eps: f64, sigma: [f64; 3], rho: f64) -> [f64; 3] {
    if eps == 0.0 {
        return [0.0; 3];
    }
    let (sxx, syy, sxy) = (sigma[0], sigma[1], sigma[2]);
    let (mean, d) = (0.5 * (sxx + syy), 0.5 * (sxx - syy));
    let radius = (d * d + sxy * sxy).sqrt();
    let (c2, s2) = if radius > 0.0 {
        (d / radius, sxy / radius)
    } else {
        (1.0, 0.0)
    };
    let (cc, ss, cs) = (0.5 * (1.0 + c2), 0.5 * (1.0 - c2), 0.5 * s2);
    let (p1, p2) = (mean + radius, mean - radius);
    let r1 = if p1 > 0.0 { -eps * p1 / (rho * rho) } else { 0.0 };
    let r2 = if p2 > 0.0 { -eps * p2 / (rho * rho) } else { 0.0 };
    [cc * r1 + ss * r2, ss * r1 + cc * r2, cs * (r1 - r2)]
}

/// Per-particle sums over pairs for the first `n` particles, each pair of the
/// forward lists once: `pair(i, j)` gives (i's share, j's share), j's used only
/// when j < n (a ghost's is never needed), None for no contribution; `own(i)`
/// starts i's sum. Summed in the same fixed blocks as the rates, so the result
/// does not depend on the thread count.
fn block_pair_sums<const K: usize>(
    n: usize,
    nb: &Neighbours,
    threads: usize,
    own: impl Fn(usize) -> [f64; K] + Sync,
    pair: impl Fn(usize, usize) -> Option<([f64; K], [f64; K])> + Sync,
) -> Vec<[f64; K]> {
    let add = |t: &mut [f64; K], v: &[f64; K]| {
        for k in 0..K {
            t[k] += v[k];
        }
    };
    let particle = |i: usize, acc: &mut [[f64; K]], lo: usize| {
        let mut mine = own(i);
        for &j in nb.of(i) {
            let j = j as usize;
            debug_assert!(
                j >= n || j > i,
                "a forward list holds each pair once, from its lower index"
            );
            if let Some((a, b)) = pair(i, j) {
                add(&mut mine, &a);
                if j < n {
                    add(&mut acc[j - lo], &b);
                }
            }
        }
        add(&mut acc[i - lo], &mine);
    };
    block_sums(n, nb, threads, [0.0; K], particle, add)
}

/// Sums over the first `n` particles' forward pair lists in CHUNKS fixed
/// contiguous blocks, each buffer starting at `zero`: `particle(i, acc, lo)` adds particle i's pairs into the
/// block's buffer `acc`, which holds particles `lo..`; the buffers are then
/// added in block order with `add`, so the result does not depend on the
/// thread count. A block's buffer spans only the particles its pairs reach:
/// from its first particle to the highest real partner (the lists are sorted
/// by cell, so this is a band of a few rows past the block), not all n.
/// Adding the blocks in order over their spans gives the same sums as adding
/// full-length buffers whose other entries are zero.
fn block_sums<T: Clone + Send + Sync>(
    n: usize,
    nb: &Neighbours,
    threads: usize,
    zero: T,
    particle: impl Fn(usize, &mut [T], usize) + Sync,
    add: impl Fn(&mut T, &T) + Sync,
) -> Vec<T> {
    let per = n.div_ceil(CHUNKS);
    let blocks: Vec<(usize, Vec<T>)> = par_map(CHUNKS, threads.min(CHUNKS), |c| {
        let (lo, hi) = ((c * per).min(n), ((c + 1) * per).min(n));
        // The lists' owners are the n particles (ghosts are never owners in
        // the solver's forward lists); the cap keeps a list built with more
        // owners than n from widening the span past the buffers' particles.
        let reach = nb.reach(lo, hi).min(n);
        let mut acc = vec![zero.clone(); reach - lo];
        for i in lo..hi {
            particle(i, &mut acc, lo);
        }
        (lo, acc)
    });
    // Each particle's sum, from zero through the blocks in block order (the
    // same additions in the same order as adding whole buffers), computed in
    // parallel over the particles: done serially, this was 2% of a step's samples.
    par_map(n, threads, |i| {
        let mut t = zero.clone();
        for (lo, b) in &blocks {
            if let Some(v) = i.checked_sub(*lo).and_then(|k| b.get(k)) {
                add(&mut t, v);
            }
        }
        t
    })
}

/// What the pair sums of one rate evaluation read: the per-particle records,
/// the forward neighbour lists, the wall table and the constants.
#[derive(Clone, Copy)]
struct PairSums<'a> {
    pre: &'a [Pre],
    nb: &'a Neighbours,
    /// The real particles (the rest of `pre` are ghosts).
    n: usize,
    walls: &'a [WallKind],
    kernel: CubicSpline,
    nose: Option<&'a NoseSurface>,
    face_y: f64,
    wall_v: f64,
    alpha: f64,
    beta: f64,
    h: f64,
    inv_w_dx: f64,
    /// delta-SPH's 2 delta h c0 (m^2/s).
    diffuse: f64,
    flat_face: bool,
}

/// Particle i's pairs (its forward list) for the rate sums: i's share into
/// `acc[i - base]` and each real partner j's mirror share into `acc[j - base]`.
///
/// Compiled once for each combination of axisymmetry (and its axial form,
/// RING for [`AxialForm::RingSymmetric`], only with AXI), density diffusion and
/// wall images, so a plane-strain run computes no r_j/r_i, a run without
/// diffusion no flux, and a run without a projectile looks up no wall kind:
/// tested per pair, those cost 30% of the loop's instructions (`benches/sph.rs`
/// under cachegrind).
#[inline(always)]
fn pair_particle<const AXI: bool, const RING: bool, const DIFFUSE: bool, const WALLS: bool>(
    c: &PairSums,
    i: usize,
    acc: &mut [Rates],
    base: usize,
) {
    let PairSums {
        pre,
        nb,
        n,
        walls,
        kernel,
        nose,
        face_y,
        wall_v,
        alpha,
        beta,
        h,
        inv_w_dx,
        diffuse,
        flat_face,
    } = *c;
    let Pre {
        x: xi,
        y: yi,
        vx: vxi,
        vy: vyi,
        rho: rhoi,
        s: si,
        r: ri,
        c: ci,
        mu: mi,
        vol: vol_i,
        inv_r: inv_ri,
        ring: ring_i,
        ..
    } = pre[i];
    // i's own sums stay in registers through its list (a store to
    // acc[j] could alias acc[i] for all the compiler knows) and are
    // added to what earlier particles gave it once, at the end.
    let mut own = Rates::default();
    // The nose's outward normal at i's nearest point, found at i's
    // first pair with a nose image.
    let mut nose_normal: Option<[f64; 2]> = None;
    for &j in nb.of(i) {
        let j = j as usize;
        let real = j < n;
        debug_assert!(
            !real || j > i,
            "a forward list holds each pair once, from its lower index"
        );
        let Pre {
            x: xj,
            y: yj,
            vx: vxj,
            vy: vyj,
            rho: rhoj,
            s: sj,
            r: rj,
            c: cj,
            mu: mj,
            vol: vol_j,
            inv_r: inv_rj,
            ring: ring_j,
            ..
        } = pre[j];
        let (dx, dy) = (xi - xj, yi - yj);
        let dist = (dx * dx + dy * dy).sqrt();
        if dist == 0.0 {
            continue;
        }
        let dw = kernel.dw_dr(dist) / dist;
        let (gx, gy) = (dw * dx, dw * dy);
        let (vx, vy) = (vxi - vxj, vyi - vyj);
        let vdotx = vx * dx + vy * dy;
        let pi = monaghan(alpha, beta, h, vdotx, dist, ci + cj, rhoi + rhoj);
        // Computed for every pair (zero artificial stresses then add
        // zero): whether a pair has one varies too often to branch on.
        let f4 = (kernel.w(dist) * inv_w_dx).powi(4);
        let txx = si[0] + sj[0] - pi + f4 * (ri[0] + rj[0]);
        let tyy = si[1] + sj[1] - pi + f4 * (ri[1] + rj[1]);
        let txy = si[2] + sj[2] + f4 * (ri[2] + rj[2]);
        // The pair force per unit mass product along grad_i W; j feels
        // the opposite (grad_j W_ji = -grad_i W_ij).
        let (mut fx, mut fy) = (txx * gx + txy * gy, txy * gx + tyy * gy);
        // The ring-symmetric axial row: the accelerations (M/2 pi)(B_i/r_i +
        // B_j/r_j) . grad W of i and the opposite of j, so M_i a_iy = -M_j a_jy
        // exactly, and the weights of the viscous push -Pi grad W in them.
        // (The default form's are the planar masses times (fx, fy), below.)
        let (mut aix, mut aiy, mut ajy, mut visc_iy, mut visc_jy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        if RING {
            let mean_inv_r = 0.5 * (inv_ri + inv_rj);
            let sxy = (si[2] + f4 * ri[2]) * inv_ri + (sj[2] + f4 * rj[2]) * inv_rj;
            let syy = (si[1] + f4 * ri[1]) * inv_ri + (sj[1] + f4 * rj[1]) * inv_rj - pi * mean_inv_r;
            let fz = sxy * gx + syy * gy;
            (aix, aiy, ajy) = (mj * fx, ring_j * fz, -ring_i * fz);
            (visc_iy, visc_jy) = (ring_j * mean_inv_r, ring_i * mean_inv_r);
        }
        let kind = if WALLS {
            walls.get(j).copied().unwrap_or(WallKind::None)
        } else {
            WallKind::None
        };
        // A curved nose and its shank push along their normal only (a
        // frictionless wall): the images' tangential push, which a
        // curved mirror does not cancel, would do friction's work on
        // the sliding particles. So i takes the whole work relative
        // to the projectile, as at a flat face, and it is the normal
        // approach speed times the normal push (docs/sph.md).
        // The viscous push's weights per row: the planar masses in the
        // default form (applied with mj below), the ring weights in the
        // ring-symmetric axial row.
        let (mut vgx, mut vgy) = if RING { (mj * gx, visc_iy * gy) } else { (gx, gy) };
        if kind == WallKind::Nose || (kind == WallKind::Side && !flat_face) {
            let [nx, ny] = if kind == WallKind::Side {
                [1.0, 0.0]
            } else {
                *nose_normal.get_or_insert_with(|| match nose {
                    Some(nose) => nose.contact(xi, yi - face_y).normal,
                    None => [0.0, 1.0],
                })
            };
            if RING {
                let f = aix * nx + aiy * ny;
                (aix, aiy) = (f * nx, f * ny);
                // The viscous push's own projection (its weights differ by row).
                let g = vgx * nx + vgy * ny;
                (vgx, vgy) = (g * nx, g * ny);
            } else {
                let f = fx * nx + fy * ny;
                (fx, fy) = (f * nx, f * ny);
                let g = gx * nx + gy * ny;
                (vgx, vgy) = (g * nx, g * ny);
            }
        }
        let vg = vx * gx + vy * gy;
        // The exact partner of the momentum equation: the pair's work
        // (v_i - (r_j/r_i) v_j) . F, half to each particle; r_j/r_i = 1 in
        // plane strain (|r| for the axis mirrors) and in the ring-symmetric
        // axial row, whose forces balance.
        let ratio = if AXI { xj.abs() * inv_ri } else { 1.0 };
        let ratio_y = if RING { 1.0 } else { ratio };
        let (wx, wy) = (vxi - ratio * vxj, vyi - ratio_y * vyj);
        {
            let r = &mut own;
            if RING {
                r.ax += aix;
                r.ay += aiy;
            } else {
                r.ax += mj * fx;
                r.ay += mj * fy;
            }
            r.drho += mj * vg;
            if DIFFUSE {
                r.drho += diffuse * (rhoi - rhoj) * dw * vol_j;
            }
            let wall = kind != WallKind::None;
            if wall {
                r.ay_wall += if RING { aiy } else { mj * fy };
            }
            // A wall ghost stands for the rigid projectile, which takes
            // the reaction at its own velocity (0, V): the whole work
            // relative to it, (v_i - V) . F, is i's, so particle,
            // projectile and heat conserve energy (the flat face's
            // balance closes within 1% instead of 5-8%). Along a curved
            // nose F is the normal push only (above): with the images'
            // tangential push too, this rule heated the fast-sliding
            // particles and made cone and ogive runs unstable at 0.4
            // mm, and half the pair's work, as between two particles,
            // left their balances 11-18% short (docs/sph.md).
            // Selects, not branches, so the common pair pays nothing.
            let (ex, ey) = if wall { (vxi, vyi - wall_v) } else { (wx, wy) };
            let share = if wall { 1.0 } else { 0.5 };
            // The viscous part of that work (force -Pi grad W), booked apart.
            if RING {
                r.de -= share * (ex * aix + ey * aiy);
                r.de_visc += share * pi * (ex * vgx + ey * vgy);
            } else {
                r.de -= share * mj * (ex * fx + ey * fy);
                r.de_visc += share * mj * pi * (ex * vgx + ey * vgy);
            }
            // grad v_i = sum_j (m_j / rho_j) (v_j - v_i) (x) grad_i W_ij.
            r.grad_v[0][0] -= vol_j * vx * gx;
            r.grad_v[0][1] -= vol_j * vx * gy;
            r.grad_v[1][0] -= vol_j * vy * gx;
            r.grad_v[1][1] -= vol_j * vy * gy;
        }
        if real {
            // j's share: the force -F, v_ji = -v_ij, grad_j W = -g, and
            // its own work (v_j - (r_i/r_j) v_i) . (-F).
            let ratio_j = if AXI { xi * inv_rj } else { 1.0 };
            let ratio_jy = if RING { 1.0 } else { ratio_j };
            let (ux, uy) = (vxj - ratio_j * vxi, vyj - ratio_jy * vyi);
            let r = &mut acc[j - base];
            r.ax -= mi * fx;
            r.ay += if RING { ajy } else { -mi * fy };
            r.drho += mi * vg;
            if DIFFUSE {
                r.drho -= diffuse * (rhoi - rhoj) * dw * vol_i;
            }
            if RING {
                r.de += 0.5 * (ux * mi * fx - uy * ajy);
                r.de_visc -= 0.5 * pi * (ux * mi * gx + uy * visc_jy * gy);
            } else {
                r.de += 0.5 * mi * (ux * fx + uy * fy);
                r.de_visc -= 0.5 * mi * pi * (ux * gx + uy * gy);
            }
            r.grad_v[0][0] -= vol_i * vx * gx;
            r.grad_v[0][1] -= vol_i * vx * gy;
            r.grad_v[1][0] -= vol_i * vy * gx;
            r.grad_v[1][1] -= vol_i * vy * gy;
        }
    }
    acc[i - base].add(&own);
}

/// Monaghan's artificial viscosity Pi_ij = (-alpha c_bar mu + beta mu^2)/rho_bar
/// with mu = h v.x/(r^2 + 0.01 h^2), over one division, for an approaching pair
/// (v.x < 0); a receding one (v.x >= 0) has none, and gets zero here: v.x is
/// clamped to 0, not branched on, because its sign changes from pair to pair
/// and a mispredicted branch costs more than the division. `c_sum` and
/// `rho_sum` are c_i + c_j and rho_i + rho_j.
#[inline(always)]
fn monaghan(alpha: f64, beta: f64, h: f64, vdotx: f64, dist: f64, c_sum: f64, rho_sum: f64) -> f64 {
    let hv = h * vdotx.min(0.0);
    let d2 = dist * dist + 0.01 * h * h;
    (-alpha * 0.5 * c_sum * hv * d2 + beta * hv * hv) / (d2 * d2 * (0.5 * rho_sum))
}

/// The kinetic energy (J) of particle i and a free punch together: what a
/// contact correction between them may take (the punch's part is left out
/// when it is driven, infinite mass).
fn contact_kinetic(p: &Particles, i: usize, punch: &Punch) -> f64 {
    let own = 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]);
    if punch.mass.is_finite() {
        own + 0.5 * punch.mass * punch.velocity * punch.velocity
    } else {
        own
    }
}

/// The columns [`Simulation::advance`] writes, for particles `lo..lo + x.len()`.
struct Advancing<'a> {
    lo: usize,
    x: &'a mut [f64],
    y: &'a mut [f64],
    vx: &'a mut [f64],
    vy: &'a mut [f64],
    rho: &'a mut [f64],
    e: &'a mut [f64],
    s: &'a mut [Deviator],
    plastic_strain: &'a mut [f64],
}

/// `f(&mut items[0]), ...` computed by `threads` workers on contiguous groups
/// of items, the results in order. The calling thread takes the first group.
fn par_each_mut<T: Send, R: Send>(items: &mut [T], threads: usize, f: impl Fn(&mut T) -> R + Sync) -> Vec<R> {
    let per = items.len().div_ceil(threads.max(1)).max(1);
    std::thread::scope(|s| {
        let mut groups = items.chunks_mut(per);
        let first = groups.next();
        let handles: Vec<_> = groups
            .map(|group| {
                let f = &f;
                s.spawn(move || group.iter_mut().map(f).collect::<Vec<R>>())
            })
            .collect();
        let mut out: Vec<R> = first.map_or_else(Vec::new, |group| group.iter_mut().map(&f).collect());
        // A worker's panic is a bug: re-raise it rather than return fewer results.
        for h in handles {
            out.extend(h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)));
        }
        out
    })
}

/// `f(0), ..., f(n - 1)` computed by `threads` workers on contiguous ranges, in order.
/// The calling thread takes the first range itself, so a call spawns one
/// thread fewer (a spawn and join cost about 40 us here, several times a step).
///
/// Each worker writes its range straight into the one output vector: no
/// per-worker vectors to copy in afterwards and no reallocation as they are
/// appended (together 2-3% of a step's samples, all on one thread).
fn par_map<T: Send, F: Fn(usize) -> T + Sync>(n: usize, threads: usize, f: F) -> Vec<T> {
    let per = n.div_ceil(threads.max(1)).max(1);
    if per >= n {
        return (0..n).map(f).collect();
    }
    let mut out: Vec<T> = Vec::with_capacity(n);
    // One range per worker, through the same scoped workers as the update's
    // pieces; a worker's panic is re-raised there (what the workers wrote is
    // then leaked, not read).
    let mut chunks: Vec<_> = out.spare_capacity_mut()[..n].chunks_mut(per).enumerate().collect();
    par_each_mut(&mut chunks, threads, |(c, chunk)| fill(chunk, *c * per, &f));
    // SAFETY: the chunks cover 0..n, and every worker has returned, so each of
    // the first n slots was written exactly once by `fill`.
    unsafe { out.set_len(n) };
    out
}

/// Writes `f(lo + k)` into `chunk[k]` for every k.
fn fill<T>(chunk: &mut [std::mem::MaybeUninit<T>], lo: usize, f: &impl Fn(usize) -> T) {
    for (k, slot) in chunk.iter_mut().enumerate() {
        slot.write(f(lo + k));
    }
}

/// A plane-strain SPH simulation of one material.
pub struct Simulation {
    /// The particles now.
    pub particles: Particles,
    /// Their material.
    pub material: Material,
    /// Numerical settings.
    pub settings: Settings,
    kernel: CubicSpline,
    w_dx: f64,
    dx: f64,
    /// Time (s).
    pub time: f64,
    /// Steps taken.
    pub steps: usize,
    /// A rigid punch in contact with the particles, if any.
    pub punch: Option<Punch>,
    /// The punch's curved nose (its shank radius the punch's), or None for a
    /// flat face.
    pub nose: Option<NoseSurface>,
    /// Particles reflected back across the punch's face (a sign of too coarse
    /// a step or spacing if it grows).
    pub reflections: usize,
    /// The momentum (kg m/s) those corrections took out of the punch's motion,
    /// positive when they slowed it (a free punch only).
    pub correction_impulse: f64,
    /// Rate evaluations (the pair sums) so far: two per step with
    /// [`Integrator::Midpoint`], one per step (and one to start) with
    /// [`Integrator::Verlet`].
    pub evaluations: usize,
    /// The rates the last Verlet step evaluated at its end, for the next.
    carried: Option<Carried>,
    viscous: f64,
    plastic: f64,
    absorbed: f64,
    contact: f64,
}

/// What a Verlet step hands the next: the rates at its end and the punch's
/// acceleration and force from them, valid while the step count and the
/// punch are as they were left.
struct Carried {
    steps: usize,
    punch: Option<Punch>,
    rates: Vec<Rates>,
    punch_acceleration: f64,
    punch_force: f64,
}

impl Simulation {
    /// For particles of spacing dx (m) with smoothing length h = 1.3 dx.
    ///
    /// # Errors
    /// [`SphError::Parameter`] for a bad material, spacing or setting, or
    /// particles whose arrays differ in length or hold non-finite values.
    pub fn new(particles: Particles, dx: f64, material: Material, settings: Settings) -> Result<Self, SphError> {
        material.validate()?;
        let kernel = CubicSpline::new(1.3 * dx)?;
        settings.validate()?;
        let p = &particles;
        let n = p.len();
        let lens = [
            p.y.len(),
            p.vx.len(),
            p.vy.len(),
            p.mass.len(),
            p.rho.len(),
            p.e.len(),
            p.s.len(),
            p.plastic_strain.len(),
            p.fix_vy.len(),
            p.fix_vx.len(),
            p.absorb.len(),
        ];
        if settings.geometry == Geometry::Axisymmetric {
            if let Some(i) = (0..n).find(|&i| p.x[i].is_nan() || p.x[i] <= 0.0) {
                return Err(SphError::Parameter(format!(
                    "particle {i} at r = {} m: an axisymmetric particle needs r > 0 (rings sit off the axis)",
                    p.x[i]
                )));
            }
        }
        if lens.iter().any(|&l| l != n) {
            return Err(SphError::Parameter("particle arrays of different lengths".into()));
        }
        if let Some(i) =
            (0..n).find(|&i| !(p.mass[i] > 0.0 && p.rho[i] > 0.0 && p.x[i].is_finite() && p.y[i].is_finite()))
        {
            return Err(SphError::Parameter(format!(
                "particle {i}: expected finite position and positive mass and density"
            )));
        }
        Ok(Simulation {
            w_dx: kernel.w(dx),
            dx,
            kernel,
            particles,
            material,
            settings,
            time: 0.0,
            steps: 0,
            punch: None,
            nose: None,
            reflections: 0,
            correction_impulse: 0.0,
            evaluations: 0,
            carried: None,
            viscous: 0.0,
            plastic: 0.0,
            absorbed: 0.0,
            contact: 0.0,
        })
    }

    /// The smoothing length (m).
    pub fn h(&self) -> f64 {
        self.kernel.h()
    }

    /// The stable step: cfl h / max(c + |v|) (s).
    pub fn stable_step(&self) -> f64 {
        // In fixed pieces on the workers (serially it was 3% of a Verlet
        // step's samples); the maximum is the same in any order.
        const PIECES: usize = 16;
        let p = &self.particles;
        let per = p.len().div_ceil(PIECES).max(1);
        let threads = crate::threads::clamp(self.settings.threads);
        let fastest = par_map(PIECES, threads.min(PIECES), |k| {
            (k * per..((k + 1) * per).min(p.len()))
                .map(|i| self.material.wave_speed(p.rho[i], p.e[i]) + p.vx[i].hypot(p.vy[i]))
                .fold(0.0, f64::max)
        })
        .into_iter()
        .fold(0.0, f64::max);
        self.settings.cfl * self.kernel.h() / fastest
    }

    /// Energies now.
    pub fn energies(&self) -> Energies {
        let p = &self.particles;
        Energies {
            kinetic: (0..p.len())
                .map(|i| 0.5 * p.mass[i] * (p.vx[i].powi(2) + p.vy[i].powi(2)))
                .sum(),
            internal: (0..p.len()).map(|i| p.mass[i] * p.e[i]).sum(),
            viscous: self.viscous,
            plastic: self.plastic,
            absorbed: self.absorbed,
            contact: self.contact,
        }
    }

    /// The artificial stress of one particle (Gray et al. 2001): -eps sigma'/rho^2
    /// for each tensile principal stress sigma', rotated back to x, y.
    fn artificial(&self, sigma: [f64; 3], rho: f64) -> [f64; 3] {
        artificial_stress(self.settings.artificial_stress, sigma, rho)
    }

    /// Which particles get ghosts, and how: a shift across the periodic edge
    /// (dy), a mirror across the axis, or a mirror across the punch's face.
    /// Chosen once per step, so both evaluations of the step see the same ghosts.
    fn ghost_map(&self, p: &Particles) -> Vec<(usize, Ghost)> {
        let reach = self.kernel.support();
        let mut map = Vec::new();
        if let Some((y0, ly)) = self.settings.periodic_y {
            for i in 0..p.len() {
                if p.y[i] < y0 + reach {
                    map.push((i, Ghost::Shift(ly)));
                } else if p.y[i] >= y0 + ly - reach {
                    map.push((i, Ghost::Shift(-ly)));
                }
            }
        }
        if self.settings.geometry == Geometry::Axisymmetric {
            map.extend((0..p.len()).filter(|&i| p.x[i] < reach).map(|i| (i, Ghost::Mirror)));
        }
        let axi = self.settings.geometry == Geometry::Axisymmetric;
        if let (Some(punch), Some(nose)) = (&self.punch, &self.nose) {
            // Within reach of the nose's surface (under its footprint r < R,
            // or beside it below the shoulder), or a little inside it, for a
            // particle the step carried just past.
            for i in 0..p.len() {
                let h = p.y[i] - punch.face;
                let footprint = p.x[i] < nose.radius() || (h < nose.length() && p.x[i] < nose.radius() + reach);
                if h > -reach && h < nose.length() + 0.5 * reach && footprint {
                    let c = nose.contact(p.x[i], h);
                    let d = c.distance;
                    // The image must lie inside the projectile: below a sharp
                    // tip the mirror through the tip point would put it in
                    // the target, beside the real particles, where it would
                    // only push them apart.
                    let image = (p.x[i] - 2.0 * d * c.normal[0], h - 2.0 * d * c.normal[1]);
                    let inside = d <= 0.0 || nose.inside(image.0.abs(), image.1);
                    if d < reach && d > -0.5 * reach && inside {
                        map.push((i, Ghost::Nose));
                        if axi && p.x[i] < reach {
                            map.push((i, Ghost::NoseMirror));
                        }
                    }
                }
                // Beside the shank, above the shoulder (or just inside it).
                let side = p.x[i] - nose.radius();
                if h >= nose.length() && side > -0.5 * reach && side < reach {
                    map.push((i, Ghost::Side));
                }
            }
        } else if let Some(punch) = &self.punch {
            // Below the face and within reach of it (a little above too, for a
            // particle the step carried just past the face).
            for i in 0..p.len() {
                if p.x[i] < punch.radius && p.y[i] > punch.face - reach && p.y[i] < punch.face + 0.5 * reach {
                    map.push((i, Ghost::Wall));
                    if axi && p.x[i] < reach {
                        map.push((i, Ghost::MirrorWall));
                    }
                }
                // Beside the shank (or just inside it), above where the face's
                // images end: the crater wall that closes on the shank meets
                // its side there. Below face + reach the face's images already
                // fill the shank, so each place in it is filled once.
                let side = p.x[i] - punch.radius;
                if p.y[i] >= punch.face + reach && side > -0.5 * reach && side < reach {
                    map.push((i, Ghost::Side));
                }
            }
        }
        map
    }

    /// The particles plus their ghosts (last), from `map`; `punch` is the
    /// punch's (face, velocity) in this state. The particles are taken, not
    /// copied: the ghosts are appended to their columns (a copy of the state
    /// was 2-3% of a step's instructions), and the first `p.len()` entries of
    /// the result are the particles unchanged.
    fn with_ghosts(&self, p: Particles, map: &[(usize, Ghost)], punch: (f64, f64)) -> Particles {
        let mut p = p;
        p.reserve(map.len());
        for &(i, g) in map {
            if let Ghost::Side = g {
                // Across r = R: the radial velocity reflected (the side does not
                // move radially), the axial kept (free slip), S_rz's sign.
                let radius = match (&self.nose, &self.punch) {
                    (Some(nose), _) => nose.radius(),
                    (None, Some(punch)) => punch.radius,
                    (None, None) => continue,
                };
                let x = 2.0 * radius - p.x[i];
                let mass = p.mass[i] * x.abs() / p.x[i];
                p.push_ghost(
                    i,
                    [x, p.y[i], -p.vx[i], p.vy[i]],
                    mass,
                    [p.s[i][0], p.s[i][1], -p.s[i][2]],
                );
                continue;
            }
            if let (Ghost::Nose | Ghost::NoseMirror, Some(nose)) = (g, &self.nose) {
                // Across the nose's tangent at the nearest point: the position
                // and the velocity relative to the punch reflected (free slip),
                // the deviator mirrored; the ring mass scaled so the mass per
                // radian, what the pair sums use, is the particle's.
                let c = nose.contact(p.x[i], p.y[i] - punch.0);
                let [nr, nz] = c.normal;
                let (x, y) = (p.x[i] - 2.0 * c.distance * nr, p.y[i] - 2.0 * c.distance * nz);
                let un = p.vx[i] * nr + (p.vy[i] - punch.1) * nz;
                let (vx, vy) = (p.vx[i] - 2.0 * un * nr, p.vy[i] - 2.0 * un * nz);
                let s = mirror_stress(p.s[i], c.normal);
                let mass = p.mass[i] * x.abs() / p.x[i];
                let (x, vx, s) = match g {
                    Ghost::NoseMirror => (-x, -vx, [s[0], s[1], -s[2]]),
                    _ => (x, vx, s),
                };
                p.push_ghost(i, [x, y, vx, vy], mass, s);
                continue;
            }
            let (x, y, vx, vy, s2) = match g {
                Ghost::Shift(dy) => (p.x[i], p.y[i] + dy, p.vx[i], p.vy[i], p.s[i][2]),
                // Mirror across the axis: r -> -r, v_r and S_rz change sign.
                Ghost::Mirror => (-p.x[i], p.y[i], -p.vx[i], p.vy[i], -p.s[i][2]),
                // Mirror across the moving face: z -> 2 face - z, the normal
                // velocity reflected about the face's (free slip), S_rz sign.
                Ghost::Wall => (
                    p.x[i],
                    2.0 * punch.0 - p.y[i],
                    p.vx[i],
                    2.0 * punch.1 - p.vy[i],
                    -p.s[i][2],
                ),
                // Both mirrors: S_rz changes sign twice.
                Ghost::MirrorWall => (
                    -p.x[i],
                    2.0 * punch.0 - p.y[i],
                    -p.vx[i],
                    2.0 * punch.1 - p.vy[i],
                    p.s[i][2],
                ),
                // Without a nose surface there are no nose ghosts.
                Ghost::Nose | Ghost::NoseMirror | Ghost::Side => continue,
            };
            p.push_ghost(i, [x, y, vx, vy], p.mass[i], [p.s[i][0], p.s[i][1], s2]);
        }
        p
    }

    /// The punch's acceleration from the wall ghosts' push on the particles:
    /// -(sum of M_i a_wall,i)/M_p (0 without a punch); `p` holds the
    /// particles the rates are of (first).
    fn punch_acceleration(&self, p: &Particles, rates: &[Rates]) -> f64 {
        self.punch.map_or(0.0, |punch| Self::punch_force(p, rates) / punch.mass)
    }

    /// The force on the punch, -(sum of M_i a_wall,i) (N, along +y).
    fn punch_force(p: &Particles, rates: &[Rates]) -> f64 {
        -rates.iter().zip(&p.mass).map(|(r, m)| m * r.ay_wall).sum::<f64>()
    }

    /// The planar mass of particle i: its mass in plane strain, M/(2 pi r) in
    /// axisymmetry (|r| for the mirror ghosts).
    #[inline]
    fn planar_mass(&self, p: &Particles, i: usize) -> f64 {
        match self.settings.geometry {
            Geometry::PlaneStrain => p.mass[i],
            Geometry::Axisymmetric => p.mass[i] / (std::f64::consts::TAU * p.x[i].abs().max(1e-3 * self.kernel.h())),
        }
    }

    /// Rates of the first `n` particles of `p` (the rest are ghosts).
    /// `walls` marks the ghosts that stand for the projectile, whose face (or
    /// tip) is at `punch.0` (m) moving at `punch.1` (m/s, along y) in this state.
    fn rates(&self, p: &Particles, nb: &Neighbours, n: usize, walls: &[WallKind], punch: (f64, f64)) -> Vec<Rates> {
        let (face_y, wall_v) = punch;
        let all = p.len();
        let m = &self.material;
        // Per particle: sigma/rho^2, the artificial stress, sound speed and volume.
        let threads = crate::threads::clamp(self.settings.threads);
        let pre: Vec<Pre> = par_map(all, threads, |i| {
            let pr = m.pressure(p.rho[i], p.e[i]);
            let sigma = [p.s[i][0] - pr, p.s[i][1] - pr, p.s[i][2]];
            let r2 = p.rho[i] * p.rho[i];
            Pre {
                x: p.x[i],
                y: p.y[i],
                vx: p.vx[i],
                vy: p.vy[i],
                rho: p.rho[i],
                p: pr,
                s: [sigma[0] / r2, sigma[1] / r2, sigma[2] / r2],
                r: self.artificial(sigma, p.rho[i]),
                c: m.wave_speed(p.rho[i], p.e[i]),
                mu: self.planar_mass(p, i),
                vol: self.planar_mass(p, i) / p.rho[i],
                inv_r: 1.0 / p.x[i].abs(),
                ring: p.mass[i] / std::f64::consts::TAU,
            }
        });
        let inv_w_dx = 1.0 / self.w_dx;
        let (alpha, beta, h) = (self.settings.alpha, self.settings.beta, self.kernel.h());
        let axi = self.settings.geometry == Geometry::Axisymmetric;
        let ring = self.settings.ring_symmetric();
        let flat_face = self.nose.is_none();
        // delta-SPH's 2 delta h c0 (1/s times m^2/s over h: the flux's scale).
        let diffuse = {
            let rho0 = m.eos.rho0();
            2.0 * self.settings.density_diffusion * h * (m.eos.bulk_modulus() / rho0).sqrt()
        };
        // Each pair once: particle i takes its share and, when j is a real
        // particle (not a ghost), j takes the mirror share; the ghosts' own
        // rates are never needed. The particles are split into CHUNKS fixed
        // contiguous blocks, each summed into its own buffer and the buffers
        // added in order, so the result does not depend on the thread count.
        // `acc` holds the rates of particles `base..`.
        let sums = PairSums {
            pre: &pre,
            nb,
            n,
            walls,
            kernel: self.kernel,
            nose: self.nose.as_ref(),
            face_y,
            wall_v,
            alpha,
            beta,
            h,
            inv_w_dx,
            diffuse,
            flat_face,
        };
        let any_walls = walls.iter().any(|&k| k != WallKind::None);
        let pairs = |i: usize, acc: &mut [Rates], base: usize| match (axi, ring, diffuse != 0.0, any_walls) {
            (false, _, false, false) => pair_particle::<false, false, false, false>(&sums, i, acc, base),
            (false, _, false, true) => pair_particle::<false, false, false, true>(&sums, i, acc, base),
            (false, _, true, false) => pair_particle::<false, false, true, false>(&sums, i, acc, base),
            (false, _, true, true) => pair_particle::<false, false, true, true>(&sums, i, acc, base),
            (true, false, false, false) => pair_particle::<true, false, false, false>(&sums, i, acc, base),
            (true, false, false, true) => pair_particle::<true, false, false, true>(&sums, i, acc, base),
            (true, false, true, false) => pair_particle::<true, false, true, false>(&sums, i, acc, base),
            (true, false, true, true) => pair_particle::<true, false, true, true>(&sums, i, acc, base),
            (true, true, false, false) => pair_particle::<true, true, false, false>(&sums, i, acc, base),
            (true, true, false, true) => pair_particle::<true, true, false, true>(&sums, i, acc, base),
            (true, true, true, false) => pair_particle::<true, true, true, false>(&sums, i, acc, base),
            (true, true, true, true) => pair_particle::<true, true, true, true>(&sums, i, acc, base),
        };
        let mut summed = block_sums(n, nb, threads, Rates::default(), pairs, Rates::add);
        if self.settings.acceleration_correction > 0.0 {
            self.correct_acceleration(p, nb, n, &pre, &mut summed);
        }
        let post = |i: usize| -> Rates {
            let mut r = summed[i];
            if axi {
                // Hoop sources; particles sit off the axis (r > 0) by construction.
                let rr = p.x[i].max(1e-3 * h);
                let rho = p.rho[i];
                let pr = pre[i].p;
                let (srr, srz) = (p.s[i][0] - pr, p.s[i][2]);
                let stt = -(p.s[i][0] + p.s[i][1]) - pr;
                // Whole at every ring, the innermost included. The hoop rate is
                // the ring's own: a ring of radius r moving out at v_r stretches
                // at v_r/r exactly. The hoop forces (sigma_rr - sigma_tt)/r and
                // sigma_rz/r are that rate's and the shear's partners in the
                // work (with the pair term's r_j/r_i, what the r-weighted
                // divergence needs), so the elastic system's work balances.
                // Blending either by w = r/h within h of the axis (the rate
                // into dv_r/dr, the axial force into a neighbour sum for
                // d sigma_rz/dr, its limit on the axis) would leave a term with
                // no partner in the work: such a blended axial force remakes the
                // particle-scale motion of a held punch's target (30 J of
                // viscous work per 75 us at 0.566 mm, against 3-7 J without),
                // and the held stress creeps (docs/sph.md).
                let hoop = p.vx[i] / rr;
                r.d_out = hoop;
                r.drho -= rho * hoop;
                r.ax += (srr - stt) / (rho * rr);
                // The hoop forces' work leaves the internal energy, so the total
                // is conserved; with the pair term's r_j/r_i this sums to the hoop
                // stress power sigma_tt v_r / (rho r) in the continuum. The
                // ring-symmetric axial row has sigma_rz/r inside its pair sum.
                if ring {
                    r.de -= p.vx[i] * (srr - stt) / (rho * rr);
                } else {
                    r.ay += srz / (rho * rr);
                    r.de -= (p.vx[i] * (srr - stt) + p.vy[i] * srz) / (rho * rr);
                }
            }
            if p.absorb[i] != Absorb::No {
                // Dashpots at the particle's state velocity; c from the
                // reference density (the impedance of the undisturbed solid).
                let rho0 = m.eos.rho0();
                let (cl, cs) = (m.wave_speed(rho0, 0.0), (m.shear_modulus / rho0).sqrt());
                let (cx, cy) = if p.absorb[i] == Absorb::NormalX {
                    (cl, cs)
                } else {
                    (cs, cl)
                };
                let (ax, ay) = (-cx * p.vx[i] / self.dx, -cy * p.vy[i] / self.dx);
                r.ax += ax;
                r.ay += ay;
                r.absorbed = -(ax * p.vx[i] + ay * p.vy[i]);
            }
            if p.fix_vy[i] {
                r.ay = 0.0;
            }
            if p.fix_vx[i] {
                r.ax = 0.0;
            }
            r
        };
        par_map(n, threads, post)
    }

    /// Shaw and Reid's (2009) acceleration correction on the summed rates of
    /// the first `n` particles: each loses kappa times the kernel average of
    /// the viscous acceleration around it,
    ///
    /// ```text
    /// <a_v>_i = sum_j V_j a_v,j W_ij / sum_j V_j W_ij   (j = i included)
    /// ```
    ///
    /// (Shepard-normalised, so a uniform viscous acceleration is removed whole
    /// and a free surface needs no ghosts), less its mass-weighted mean, so the
    /// correction moves no momentum; its power goes back out of the internal
    /// energy (and out of the booked viscous heating), so no energy is made.
    fn correct_acceleration(&self, p: &Particles, nb: &Neighbours, n: usize, pre: &[Pre], summed: &mut [Rates]) {
        let kappa = self.settings.acceleration_correction;
        let (alpha, beta, h) = (self.settings.alpha, self.settings.beta, self.kernel.h());
        let ring = self.settings.ring_symmetric();
        let threads = crate::threads::clamp(self.settings.threads);
        // The viscous acceleration of each particle, -sum_j m_j Pi_ij grad W,
        // ghosts included (its pairs once, as in the rates).
        let visc = block_pair_sums::<2>(
            n,
            nb,
            threads,
            |_| [0.0; 2],
            |i, j| {
                let (dx, dy) = (p.x[i] - p.x[j], p.y[i] - p.y[j]);
                let dist = (dx * dx + dy * dy).sqrt();
                if dist == 0.0 {
                    return None;
                }
                let (vx, vy) = (p.vx[i] - p.vx[j], p.vy[i] - p.vy[j]);
                let vdotx = vx * dx + vy * dy;
                if vdotx >= 0.0 {
                    return None;
                }
                let pi = monaghan(alpha, beta, h, vdotx, dist, pre[i].c + pre[j].c, p.rho[i] + p.rho[j]);
                let dw = self.kernel.dw_dr(dist) / dist;
                let (gx, gy) = (dw * dx, dw * dy);
                let (mi, mj) = (pre[i].mu, pre[j].mu);
                // The axial row's weights, as in the rates.
                let (mi_y, mj_y) = if ring {
                    let mean_inv_r = 0.5 * (pre[i].inv_r + pre[j].inv_r);
                    (pre[i].ring * mean_inv_r, pre[j].ring * mean_inv_r)
                } else {
                    (mi, mj)
                };
                Some(([-mj * pi * gx, -mj_y * pi * gy], [mi * pi * gx, mi_y * pi * gy]))
            },
        );
        // [V a_x W, V a_y W, V W] over each particle's real neighbours and itself.
        let w0 = self.kernel.w(0.0);
        let sums = block_pair_sums::<3>(
            n,
            nb,
            threads,
            |i| {
                [
                    pre[i].vol * w0 * visc[i][0],
                    pre[i].vol * w0 * visc[i][1],
                    pre[i].vol * w0,
                ]
            },
            |i, j| {
                if j >= n {
                    return None;
                }
                let (dx, dy) = (p.x[i] - p.x[j], p.y[i] - p.y[j]);
                let w = self.kernel.w((dx * dx + dy * dy).sqrt());
                if w == 0.0 {
                    return None;
                }
                let (vi, vj) = (pre[i].vol * w, pre[j].vol * w);
                Some((
                    [vj * visc[j][0], vj * visc[j][1], vj],
                    [vi * visc[i][0], vi * visc[i][1], vi],
                ))
            },
        );
        let mut correction: Vec<[f64; 2]> = sums
            .iter()
            .map(|s| [kappa * s[0] / s[2], kappa * s[1] / s[2]])
            .collect();
        // Its mass-weighted mean, taken out so the total momentum is untouched.
        let mass: f64 = p.mass[..n].iter().sum();
        let mean = (0..n).fold([0.0; 2], |m, i| {
            [m[0] + p.mass[i] * correction[i][0], m[1] + p.mass[i] * correction[i][1]]
        });
        for (i, c) in correction.iter_mut().enumerate() {
            c[0] -= mean[0] / mass;
            c[1] -= mean[1] / mass;
            // A held velocity component gets no correction (its acceleration is
            // zeroed afterwards anyway), and so no energy is exchanged for it.
            if p.fix_vx[i] {
                c[0] = 0.0;
            }
            if p.fix_vy[i] {
                c[1] = 0.0;
            }
            let r = &mut summed[i];
            r.ax -= c[0];
            r.ay -= c[1];
            let power = p.vx[i] * c[0] + p.vy[i] * c[1];
            r.de += power;
            r.de_visc += power;
        }
    }

    /// Advances `state` in place by dt with the given rates, keeping its first
    /// `rates.len()` particles and dropping the rest (its ghosts, whose room
    /// stays for the next step's); positions move with the velocities
    /// `v_for_x` (x and y columns). Returns the plastic work done (J/m). In place, because the
    /// state's copies (this one and `with_ghosts`'s) were 5% of a step's
    /// instructions in memcpy (cachegrind, the bench's 10 steps: 42.1M of
    /// 823.5M before, 15.2M after; docs/sph.md).
    ///
    /// The particles are updated in `ADVANCE_PIECES` fixed contiguous pieces
    /// shared among the threads (a serial update was 3-5% of a step's samples,
    /// with the other core idle), and the pieces' plastic work is added in
    /// piece order, so the result does not depend on the thread count.
    fn advance(&self, state: &mut Particles, rates: &[Rates], v_for_x: (&[f64], &[f64]), dt: f64) -> f64 {
        const ADVANCE_PIECES: usize = 16;
        let m = &self.material;
        let n = rates.len();
        state.truncate(n);
        let per = n.div_ceil(ADVANCE_PIECES).max(1);
        let o = state;
        let (mass, fix_vx, fix_vy) = (&o.mass, &o.fix_vx, &o.fix_vy);
        let mut pieces: Vec<Advancing> = o.x[..n]
            .chunks_mut(per)
            .zip(o.y[..n].chunks_mut(per))
            .zip(o.vx[..n].chunks_mut(per))
            .zip(o.vy[..n].chunks_mut(per))
            .zip(o.rho[..n].chunks_mut(per))
            .zip(o.e[..n].chunks_mut(per))
            .zip(o.s[..n].chunks_mut(per))
            .zip(o.plastic_strain[..n].chunks_mut(per))
            .enumerate()
            .map(|(c, (((((((x, y), vx), vy), rho), e), s), plastic_strain))| Advancing {
                lo: c * per,
                x,
                y,
                vx,
                vy,
                rho,
                e,
                s,
                plastic_strain,
            })
            .collect();
        let threads = crate::threads::clamp(self.settings.threads);
        let work = par_each_mut(&mut pieces, threads, |a| {
            let mut plastic = 0.0;
            for k in 0..a.x.len() {
                let i = a.lo + k;
                let r = &rates[i];
                a.x[k] += dt * v_for_x.0[i];
                a.y[k] += dt * v_for_x.1[i];
                a.vx[k] = if fix_vx[i] { 0.0 } else { a.vx[k] + dt * r.ax };
                a.vy[k] = if fix_vy[i] { 0.0 } else { a.vy[k] + dt * r.ay };
                let rho = a.rho[k];
                a.rho[k] += dt * r.drho;
                let (s, dep) = strength::update(&a.s[k], &r.grad_v, r.d_out, dt, m.shear_modulus, m.yield_stress);
                a.s[k] = s;
                a.plastic_strain[k] += dep;
                // The elastic energy the return removes is dissipated: Y0 dep
                // per volume, at the density the step began with.
                let dw = if dep > 0.0 { m.yield_stress * dep / rho } else { 0.0 };
                a.e[k] += dt * r.de;
                plastic += mass[i] * dw;
            }
            plastic
        });
        drop(pieces);
        work.iter().sum()
    }

    /// What the artificial terms do in this state: the power of the
    /// artificial stress's pair forces on the particles' motion, and the
    /// parts of the force on the punch that the artificial viscosity and the
    /// artificial stress make (the rest is the stress's own push). A
    /// diagnostic, not part of a step: it evaluates the rates three times,
    /// as they are, without the artificial stress and without the viscosity,
    /// and takes the differences. Each term enters the pair force linearly,
    /// so each difference is that term's part exactly.
    pub fn artificial_parts(&mut self) -> ArtificialParts {
        let state = self.evaluation(self.particles.clone());
        let with = self.rates_at(&state);
        let ext = &state.ext;
        let force = Self::punch_force(ext, &with);
        let mut parts = ArtificialParts {
            force,
            ..Default::default()
        };
        let eps = self.settings.artificial_stress;
        if eps != 0.0 {
            self.settings.artificial_stress = 0.0;
            let without = self.rates_at(&state);
            self.settings.artificial_stress = eps;
            parts.stress_power = -with
                .iter()
                .zip(&without)
                .zip(&ext.mass)
                .map(|((a, b), m)| m * (a.de - b.de))
                .sum::<f64>();
            parts.stress_force = force - Self::punch_force(ext, &without);
        }
        let (alpha, beta) = (self.settings.alpha, self.settings.beta);
        if (alpha, beta) != (0.0, 0.0) {
            (self.settings.alpha, self.settings.beta) = (0.0, 0.0);
            let inviscid = self.rates_at(&state);
            (self.settings.alpha, self.settings.beta) = (alpha, beta);
            parts.viscous_force = force - Self::punch_force(ext, &inviscid);
        }
        parts
    }

    /// What a rate evaluation of `particles` (the simulation's own state,
    /// taken or cloned) needs: the state with its ghosts appended, the
    /// neighbour lists of its first n entries, the ghost map, the wall kinds
    /// and the punch (face, velocity). Shared by [`Simulation::step`] and
    /// [`Simulation::artificial_parts`], so the diagnostic sees the step's
    /// own state.
    fn evaluation(&self, particles: Particles) -> Evaluation {
        self.evaluation_at(particles, self.punch_state())
    }

    /// The punch's face height and velocity (m, m/s); zeros without one.
    fn punch_state(&self) -> (f64, f64) {
        self.punch.map_or((0.0, 0.0), |p| (p.face, p.velocity))
    }

    /// As [`Simulation::evaluation`], with the punch's face height and
    /// velocity given (m, m/s): a Verlet step's predicted punch.
    fn evaluation_at(&self, particles: Particles, punch: (f64, f64)) -> Evaluation {
        let n = particles.len();
        let map = self.ghost_map(&particles);
        let walls = wall_kinds(n, &map);
        let ext = self.with_ghosts(particles, &map, punch);
        let nb = Neighbours::build_forward(&ext.x, &ext.y, self.kernel.support(), self.settings.threads, n);
        Evaluation {
            n,
            ext,
            nb,
            map,
            walls,
            punch,
        }
    }

    /// The rates of an [`Evaluation`]'s state, with the settings as they are.
    fn rates_at(&self, e: &Evaluation) -> Vec<Rates> {
        self.rates(&e.ext, &e.nb, e.n, &e.walls, e.punch)
    }

    /// One step of dt (s) by the settings' [`Integrator`], neighbours found
    /// once; then the contact corrections.
    pub fn step(&mut self, dt: f64) {
        let end = match self.settings.integrator {
            Integrator::Midpoint => {
                self.step_midpoint(dt);
                None
            }
            Integrator::Verlet => Some(self.step_verlet(dt)),
        };
        self.correct_contact();
        self.time += dt;
        self.steps += 1;
        // The end's rates are carried for the state the step leaves, contact
        // corrections included, and for the punch as it is now.
        self.carried = end.map(|(rates, punch_acceleration, punch_force)| Carried {
            steps: self.steps,
            punch: self.punch,
            rates,
            punch_acceleration,
            punch_force,
        });
    }

    /// Velocity Verlet with the trapezoidal corrector ([`Integrator::Verlet`]):
    /// one rate evaluation, at the predicted end of the step. Returns that
    /// evaluation's rates and the punch's acceleration and force from them,
    /// for the next step's start.
    fn step_verlet(&mut self, dt: f64) -> (Vec<Rates>, f64, f64) {
        let mut base = std::mem::take(&mut self.particles);
        let n = base.len();
        let carried = self
            .carried
            .take()
            .filter(|c| c.steps == self.steps && c.punch == self.punch && c.rates.len() == n);
        let (r0, a0, f0) = match carried {
            Some(c) => (c.rates, c.punch_acceleration, c.punch_force),
            None => {
                let e = self.evaluation(base);
                let r = self.rates_at(&e);
                self.evaluations += 1;
                let (a, f) = (self.punch_acceleration(&e.ext, &r), Self::punch_force(&e.ext, &r));
                base = e.ext;
                base.truncate(n);
                (r, a, f)
            }
        };
        // The half-step velocities move the positions: x + dt v + dt^2 a / 2.
        let threads = crate::threads::clamp(self.settings.threads);
        let vhx = par_map(n, threads, |i| base.vx[i] + 0.5 * dt * r0[i].ax);
        let vhy = par_map(n, threads, |i| base.vy[i] + 0.5 * dt * r0[i].ay);
        // The predicted end: everything advanced by the start's rates.
        let mut pred = base.prefix_with_room(n, n / 8 + 16);
        self.advance(&mut pred, &r0, (&vhx, &vhy), dt);
        let punch0 = self.punch_state();
        let punch1 = (punch0.0 + dt * (punch0.1 + 0.5 * dt * a0), punch0.1 + dt * a0);
        let end = self.evaluation_at(pred, punch1);
        let r1 = self.rates_at(&end);
        self.evaluations += 1;
        let (a1, f1) = (self.punch_acceleration(&end.ext, &r1), Self::punch_force(&end.ext, &r1));
        drop(end);
        // The trapezoid of the start's and the end's rates advances the base.
        let mean: Vec<Rates> = par_map(n, threads, |i| r0[i].mean(&r1[i]));
        let plastic = self.advance(&mut base, &mean, (&vhx, &vhy), dt);
        self.book(&mean, &base.mass, dt, plastic);
        self.particles = base;
        if let Some(p) = &mut self.punch {
            p.force = 0.5 * (f0 + f1);
            p.face = punch1.0;
            p.velocity += 0.5 * dt * (a0 + a1);
            p.deceleration = 0.5 * (a0 + a1);
        }
        (r1, a1, f1)
    }

    /// One step of dt (s): midpoint predictor-corrector, neighbours found once.
    fn step_midpoint(&mut self, dt: f64) {
        // The step's base state with its ghosts appended; its first n entries
        // are the particles, which are taken back at the end of the step.
        let particles = std::mem::take(&mut self.particles);
        let Evaluation {
            n,
            ext,
            nb,
            map,
            walls,
            punch: punch0,
        } = self.evaluation(particles);
        let r0 = self.rates(&ext, &nb, n, &walls, punch0);
        let mut half = ext.prefix_with_room(n, map.len() + map.len() / 8 + 16);
        self.advance(&mut half, &r0, (&ext.vx, &ext.vy), 0.5 * dt);
        // The punch by the same midpoint rule: its force is the reaction to the
        // wall ghosts' push on the particles (momentum is conserved).
        let a0 = self.punch_acceleration(&ext, &r0);
        let punch_half = (punch0.0 + 0.5 * dt * punch0.1, punch0.1 + 0.5 * dt * a0);
        // The same ghosts and neighbour list serve the half step.
        let half = self.with_ghosts(half, &map, punch_half);
        let r1 = self.rates(&half, &nb, n, &walls, punch_half);
        self.evaluations += 2;
        let a1 = self.punch_acceleration(&ext, &r1);
        let force = Self::punch_force(&ext, &r1);
        if let Some(p) = &mut self.punch {
            p.force = force;
            p.face += dt * punch_half.1;
            p.velocity += dt * a1;
            p.deceleration = a1;
        }
        // The corrector updates the base state in place: it is not needed again.
        let mut next = ext;
        let plastic = self.advance(&mut next, &r1, (&half.vx, &half.vy), dt);
        self.book(&r1, &next.mass, dt, plastic);
        self.particles = next;
    }

    /// Books a step's dissipation: the viscous heating and the absorbing
    /// boundaries' take at the rates that advanced it over dt, and the
    /// plastic work its stress update returned (J; J/m in plane strain).
    fn book(&mut self, rates: &[Rates], mass: &[f64], dt: f64, plastic: f64) {
        self.viscous += dt * rates.iter().zip(mass).map(|(r, m)| m * r.de_visc).sum::<f64>();
        self.plastic += plastic;
        self.absorbed += dt * rates.iter().zip(mass).map(|(r, m)| m * r.absorbed).sum::<f64>();
    }

    /// Puts back a particle the step carried inside the projectile.
    fn correct_contact(&mut self) {
        if let (Some(punch), Some(nose)) = (&mut self.punch, &self.nose) {
            // A particle the step carried inside the projectile is put back
            // across the nearer of the nose surface and the shank's side. Across
            // the nose, if it was moving into it, it and the punch exchange the
            // normal impulse that stops their approach (an inelastic contact
            // along the normal, the punch moving along the axis only).
            let p = &mut self.particles;
            for i in 0..p.len() {
                let h = p.y[i] - punch.face;
                if !nose.inside(p.x[i], h) {
                    continue;
                }
                let c = nose.contact(p.x[i], h);
                let side = nose.radius() - p.x[i];
                let free = punch.mass.is_finite();
                let before = contact_kinetic(p, i, punch);
                if h >= nose.length() && side < -c.distance {
                    p.x[i] = 2.0 * nose.radius() - p.x[i];
                    p.vx[i] = p.vx[i].max(0.0);
                } else {
                    let [nr, nz] = c.normal;
                    p.x[i] -= 2.0 * c.distance * nr;
                    p.y[i] -= 2.0 * c.distance * nz;
                    let un = p.vx[i] * nr + (p.vy[i] - punch.velocity) * nz;
                    if un < 0.0 {
                        let inv_mass = 1.0 / p.mass[i] + nz * nz / punch.mass;
                        let j = -un / inv_mass;
                        p.vx[i] += j * nr / p.mass[i];
                        p.vy[i] += j * nz / p.mass[i];
                        let dv = -j * nz / punch.mass;
                        if free {
                            self.correction_impulse += punch.mass * dv;
                            punch.velocity += dv;
                        }
                    }
                }
                if free {
                    self.contact += before - contact_kinetic(p, i, punch);
                }
                self.reflections += 1;
            }
        } else if let Some(punch) = &mut self.punch {
            // A particle the step carried past the face is put back across it
            // and shares the face's normal velocity, the momentum it gains
            // taken from the punch (an inelastic contact): it must not pass.
            let p = &mut self.particles;
            for i in 0..p.len() {
                if p.x[i] < punch.radius && p.y[i] > punch.face {
                    let free = punch.mass.is_finite();
                    let before = contact_kinetic(p, i, punch);
                    if p.y[i] - punch.face < punch.radius - p.x[i] {
                        // Nearer the face: back below it, sharing its normal velocity.
                        p.y[i] = 2.0 * punch.face - p.y[i];
                        let common = if punch.mass.is_finite() {
                            (punch.mass * punch.velocity + p.mass[i] * p.vy[i]) / (punch.mass + p.mass[i])
                        } else {
                            // A driven punch keeps its velocity.
                            punch.velocity
                        };
                        p.vy[i] = common;
                        if punch.mass.is_finite() {
                            self.correction_impulse += punch.mass * (common - punch.velocity);
                        }
                        punch.velocity = common;
                    } else {
                        // Nearer the side: back outside the shank, at rest radially.
                        p.x[i] = 2.0 * punch.radius - p.x[i];
                        p.vx[i] = p.vx[i].max(0.0);
                    }
                    if free {
                        self.contact += before - contact_kinetic(p, i, punch);
                    }
                    self.reflections += 1;
                }
            }
        }
    }

    /// Steps at the stable step until `t_end` (s); returns the steps taken.
    pub fn run_until(&mut self, t_end: f64) -> usize {
        let start = self.steps;
        while self.time < t_end {
            let dt = self.stable_step().min(t_end - self.time);
            if dt.is_nan() || dt <= 0.0 {
                break;
            }
            self.step(dt);
        }
        self.steps - start
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solid() -> Material {
        Material {
            eos: Eos::Linear {
                rho0: 2710.0,
                bulk_modulus: 67.5e9,
            },
            shear_modulus: 25.9e9,
            yield_stress: f64::INFINITY,
            tension_cutoff: f64::INFINITY,
        }
    }

    fn axisymmetric() -> Settings {
        Settings {
            alpha: 0.0,
            beta: 0.0,
            artificial_stress: 0.0,
            geometry: Geometry::Axisymmetric,
            ..Default::default()
        }
    }

    /// A target of rings (spacing dx, radius and depth in spacings) with the
    /// particles inside a nose whose tip is at z = tip removed, every particle
    /// compressed by 1% (a uniform pressure p0, no deviator), and the punch
    /// held there: the axial force of the contact ghosts on it, over
    /// p0 pi R^2. Uniform pressure pushes any body of revolution by p0 times its
    /// projected area, whatever its nose.
    fn hydrostatic_force_ratio(nose: Option<&crate::nose::Nose>, dx: f64) -> f64 {
        let (sim, r, p0) = hydrostatic(nose, dx);
        Simulation::punch_force(&sim.particles, &r) / (p0 * std::f64::consts::PI * HYDROSTATIC_RADIUS.powi(2))
    }

    /// The shank's radius in [`hydrostatic`] (m).
    const HYDROSTATIC_RADIUS: f64 = 3.2e-3;

    /// The set-up of [`hydrostatic_force_ratio`]: the simulation with its punch,
    /// the particles' rates and the uniform pressure p0 (Pa).
    fn hydrostatic(nose: Option<&crate::nose::Nose>, dx: f64) -> (Simulation, Vec<Rates>, f64) {
        let radius = HYDROSTATIC_RADIUS;
        let tip = -12e-3;
        let surface = nose.map(|n| NoseSurface::new(n, radius).unwrap());
        let (nr, nz) = ((24e-3 / dx) as usize, (32e-3 / dx) as usize);
        let all = Particles::rings(nr, nz, dx, -(nz as f64 - 0.5) * dx, 2710.0);
        let keep: Vec<usize> = (0..all.len())
            .filter(|&i| match &surface {
                Some(s) => !s.inside(all.x[i], all.y[i] - tip),
                None => !(all.x[i] < radius && all.y[i] > tip),
            })
            .collect();
        let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
        let n = keep.len();
        let mut p = Particles::rings(n, 1, dx, 0.0, 2710.0);
        p.x = pick(&all.x);
        p.y = pick(&all.y);
        p.mass = pick(&all.mass);
        p.rho = vec![2710.0 * 1.01; n];
        let mut sim = Simulation::new(p, dx, solid(), axisymmetric()).unwrap();
        sim.nose = surface;
        sim.punch = Some(Punch {
            mass: f64::INFINITY,
            radius,
            face: tip,
            velocity: 0.0,
            deceleration: 0.0,
            force: 0.0,
        });
        let r = sim.rates_at(&sim.evaluation(sim.particles.clone()));
        let p0 = solid().eos.pressure(2710.0 * 1.01, 0.0);
        (sim, r, p0)
    }

    #[test]
    fn a_verlet_step_carries_its_end_rates_only_while_the_punch_is_as_it_left_it() {
        // The held punch on the compressed target: a Verlet run evaluates the
        // start once and then once a step; a new drive speed, or a midpoint
        // step in between, makes the next Verlet step evaluate its start
        // again, so no step starts from rates of another punch.
        let (mut sim, _, _) = hydrostatic(None, 2e-3);
        sim.settings.integrator = Integrator::Verlet;
        let dt = 0.5 * sim.stable_step();
        sim.step(dt);
        assert_eq!(sim.evaluations, 2, "the start and the end");
        sim.step(dt);
        sim.step(dt);
        assert_eq!(sim.evaluations, 4, "one a step");
        sim.punch.as_mut().unwrap().velocity = -10.0;
        sim.step(dt);
        assert_eq!(sim.evaluations, 6, "a new drive speed: the start again");
        sim.step(dt);
        assert_eq!(sim.evaluations, 7);
        sim.settings.integrator = Integrator::Midpoint;
        sim.step(dt);
        assert_eq!(sim.evaluations, 9, "the midpoint rule evaluates twice");
        sim.settings.integrator = Integrator::Verlet;
        sim.step(dt);
        assert_eq!(sim.evaluations, 11, "nothing carried over a midpoint step");
        assert!(sim.particles.e.iter().chain(&sim.particles.rho).all(|v| v.is_finite()));
    }

    #[test]
    fn the_artificial_stress_power_is_what_its_forces_do_on_the_motion() {
        // A plane-strain block in tension (where the artificial stress acts)
        // with scattered velocities: the power the diagnostic reports, taken
        // from the internal energy's rate, is the power of the artificial
        // stress's forces on the particles, sum m v . (a_with - a_without),
        // because the pair form conserves energy pair by pair.
        let dx = 1e-3;
        let mut p = Particles::lattice(12, 12, dx, 0.0, 0.0, 2710.0 * 0.99);
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for i in 0..p.len() {
            p.vx[i] = 10.0 * next();
            p.vy[i] = 10.0 * next();
            p.s[i] = [0.2e9, -0.1e9, 0.05e9];
        }
        let settings = Settings {
            artificial_stress: 0.3,
            threads: 1,
            ..Default::default()
        };
        let mut sim = Simulation::new(p, dx, solid(), settings).unwrap();
        let n = sim.particles.len();
        let nb = Neighbours::build_forward(&sim.particles.x, &sim.particles.y, sim.kernel.support(), 1, n);
        let with = sim.rates(&sim.particles, &nb, n, &[], (0.0, 0.0));
        sim.settings.artificial_stress = 0.0;
        let without = sim.rates(&sim.particles, &nb, n, &[], (0.0, 0.0));
        let p = &sim.particles;
        let motion: f64 = (0..n)
            .map(|i| p.mass[i] * (p.vx[i] * (with[i].ax - without[i].ax) + p.vy[i] * (with[i].ay - without[i].ay)))
            .sum();
        let scale: f64 = (0..n)
            .map(|i| p.mass[i] * (p.vx[i] * with[i].ax).abs() + p.mass[i] * (p.vy[i] * with[i].ay).abs())
            .sum();
        assert_eq!(
            sim.artificial_parts().stress_power,
            0.0,
            "none without an artificial stress"
        );
        sim.settings.artificial_stress = 0.3;
        let got = sim.artificial_parts().stress_power;
        assert!(
            motion.abs() > 1e-6 * scale,
            "the artificial stress acts here: {motion} W of {scale}"
        );
        assert!(
            (got - motion).abs() < 1e-9 * scale,
            "reported {got} W against {motion} W on the motion"
        );
        assert_eq!(sim.settings.artificial_stress, 0.3, "the setting is restored");
    }

    #[test]
    fn the_viscous_part_of_the_punch_force_is_all_that_its_speed_adds() {
        // A flat punch pressed on a target at uniform pressure. In one
        // evaluation the stress's push does not depend on the velocities, so
        // what moving the punch adds to its force is the viscosity's part,
        // and with the linear term alone (beta 0) that part is linear in the
        // speed. At rest it is zero, and in compression the artificial
        // stress has no part.
        let (mut sim, _, _) = hydrostatic(None, 1e-3);
        (sim.settings.alpha, sim.settings.artificial_stress) = (1.0, 0.3);
        let mut at = |speed: f64| {
            if let Some(p) = &mut sim.punch {
                p.velocity = -speed;
            }
            sim.artificial_parts()
        };
        let parts = at(0.0);
        let rest = parts.force;
        assert!(rest > 0.0, "the target pushes the punch up: {rest} N");
        assert_eq!(parts.viscous_force, 0.0, "no viscosity at rest");
        assert_eq!(parts.stress_force, 0.0, "no artificial stress in compression");
        let slow = at(10.0);
        let one = slow.force;
        let fast = at(20.0);
        assert!(
            slow.viscous_force > 1e-3 * rest,
            "the viscosity resists the approach: {} N against {rest} N",
            slow.viscous_force
        );
        assert!(
            ((one - rest) - slow.viscous_force).abs() < 1e-9 * rest,
            "the speed adds {} N, the viscous part is {} N",
            one - rest,
            slow.viscous_force
        );
        assert!(
            (fast.viscous_force - 2.0 * slow.viscous_force).abs() < 1e-9 * slow.viscous_force,
            "linear in the speed: {} N at 20 m/s against {} N at 10 m/s",
            fast.viscous_force,
            slow.viscous_force
        );
        assert_eq!(
            (sim.settings.alpha, sim.settings.beta),
            (1.0, 0.0),
            "the settings are restored"
        );
    }

    #[test]
    fn a_uniform_pressure_holds_the_crater_wall_against_a_flat_shank() {
        // The crater wall beside a flat punch's shank, at uniform pressure p0,
        // is at rest: the side's mirror ghosts balance the pressure that would
        // otherwise push the wall's first layers into the shank.
        let dx = 0.4e-3;
        let (sim, r, p0) = hydrostatic(None, dx);
        let (face, reach) = (sim.punch.unwrap().face, sim.kernel.support());
        // The pressure gradient across one spacing: the scale of the push.
        let scale = p0 / (2710.0 * dx);
        let mut checked = 0;
        for (i, ri) in r.iter().enumerate() {
            let (x, y) = (sim.particles.x[i], sim.particles.y[i]);
            if x > HYDROSTATIC_RADIUS && x < HYDROSTATIC_RADIUS + 2.0 * dx && y > face + reach && y < -reach {
                // Without the side's ghosts: -0.87 of the scale on the first
                // layer, -0.11 on the second (checked).
                assert!(
                    ri.ax.abs() < 1e-9 * scale && ri.ay.abs() < 1e-9 * scale,
                    "crater wall at r {x} m, z {y} m: a = ({}, {}) m/s^2, against {scale}",
                    ri.ax,
                    ri.ay
                );
                checked += 1;
            }
        }
        assert!(checked > 40, "{checked} wall particles checked");
    }

    #[test]
    fn a_mirrored_deviator_keeps_its_invariants_and_mirrors_back() {
        let s = [3e8, -1e8, 2e8];
        assert_eq!(mirror_stress(s, [0.0, 1.0]), [3e8, -1e8, -2e8]);
        assert_eq!(mirror_stress(s, [1.0, 0.0]), [3e8, -1e8, -2e8]);
        for angle in [0.1f64, 0.7, 1.2, 2.9] {
            let n = [angle.cos(), angle.sin()];
            let m = mirror_stress(s, n);
            // Trace and determinant of the in-plane block are invariant.
            assert!((m[0] + m[1] - (s[0] + s[1])).abs() < 1e-6);
            let det = |t: [f64; 3]| t[0] * t[1] - t[2] * t[2];
            assert!((det(m) - det(s)).abs() < 1e-7 * det(s).abs().max(1e16));
            let back = mirror_stress(m, n);
            for k in 0..3 {
                assert!((back[k] - s[k]).abs() < 1e-6, "{angle}: {back:?}");
            }
        }
        // Across the diagonal (n at 45 degrees) the normal stresses swap.
        let d = std::f64::consts::FRAC_1_SQRT_2;
        let m = mirror_stress(s, [d, -d]);
        assert!((m[0] - s[1]).abs() < 1e-6 && (m[1] - s[0]).abs() < 1e-6 && (m[2] - s[2]).abs() < 1e-6);
    }

    #[test]
    fn uniform_pressure_pushes_every_nose_by_its_projected_area() {
        // The mirror ghosts' force on a nose converges to p0 pi R^2 as the
        // spacing falls (the error is the particles' uneven distance from a
        // surface the lattice does not follow). Measured, F/(p0 pi R^2), with
        // the curved images' push along the nose's normal only:
        //   spacing  flat   hemisphere  cone 30 deg  ogive CRH 3
        //   0.8 mm   1.024  1.216       1.361        1.638
        //   0.4 mm   0.999  0.787       1.151        1.143
        //   0.2 mm   0.993  0.899       1.011        0.984
        // (with their whole push, before: 1.240, 1.328, 1.382; 0.815, 1.175,
        // 1.144; 0.905, 1.040, 0.979), so curved-nose runs need 0.2 mm (R/16)
        // for a contact force within 10% (docs/sph.md). The flat face's follows the lattice; it
        // read 0.886, 0.934 and 0.961 before its shank had side ghosts, which
        // fill the shank above the face's images, so each place in the
        // projectile is filled once.
        use crate::nose::{Cone, Hemisphere, Nose, Ogive};
        let noses = [
            None,
            Some(Nose::Hemisphere(Hemisphere)),
            Some(Nose::Cone(Cone::new(30f64.to_radians()).unwrap())),
            Some(Nose::Ogive(Ogive::new(3.0).unwrap())),
        ];
        for (dx, tol) in [(0.4e-3, 0.25), (0.2e-3, 0.11)] {
            for nose in &noses {
                let ratio = hydrostatic_force_ratio(nose.as_ref(), dx);
                let name = nose.as_ref().map_or("flat face".to_string(), |n| n.describe());
                let tol = if nose.is_none() { 0.01 } else { tol };
                assert!((ratio - 1.0).abs() < tol, "{name} at {dx} m: F / (p0 pi R^2) = {ratio}");
            }
        }
    }

    #[test]
    fn axisymmetric_operators_give_the_hoop_terms_up_to_the_axis() {
        // Uniform radial expansion v_r = a r: div v = 2a (a from dv_r/dr, a from
        // the hoop rate v_r/r), at every ring, the innermost included (mirror
        // ghosts complete its kernel).
        let dx = 1e-3;
        let rates_of = |set: &dyn Fn(&mut Particles, usize)| ring_block_rates(axisymmetric(), set);
        let a = 1e3;
        let (_, r) = rates_of(&|p, i| p.vx[i] = a * p.x[i]);
        for ring in 0..15 {
            let c = 10 * 20 + ring;
            // v_r/r exactly, the innermost ring too.
            assert!(
                (r[c].d_out / a - 1.0).abs() < 1e-12,
                "hoop rate at ring {ring}: {}",
                r[c].d_out
            );
            assert!(
                (r[c].grad_v[0][0] / a - 1.0).abs() < 0.03,
                "dv_r/dr at ring {ring}: {}",
                r[c].grad_v[0][0]
            );
            assert!(
                (r[c].drho / (-2.0 * 2710.0 * a) - 1.0).abs() < 0.02,
                "drho at ring {ring}: {}",
                r[c].drho
            );
            assert!(r[c].ax.abs() < 1e-9 && r[c].ay.abs() < 1e-9);
        }
        // v_r = k r^3: the hoop rate is each ring's own v_r/r = k r^2, the
        // innermost ring's too, where dv_r/dr = 3 k r^2 is three times it
        // (a blend into dv_r/dr within h of the axis would give ring 0 2.2
        // times its rate).
        let k = 1e9;
        let (sim, r) = rates_of(&|p, i| p.vx[i] = k * p.x[i].powi(3));
        for ring in 0..15 {
            let c = 10 * 20 + ring;
            let want = k * sim.particles.x[c].powi(2);
            assert!(
                (r[c].d_out / want - 1.0).abs() < 1e-12,
                "hoop rate at ring {ring}: {} vs {want}",
                r[c].d_out
            );
        }
        // A uniform deviator S_rr = s, S_zz = 0 (so S_tt = -s): the divergence in
        // cylindrical coordinates is (sigma_rr - sigma_tt)/r = 2 s / r, at every
        // ring (the axis mirrors complete the inner rings' kernels, so the
        // uniform field's pair sum vanishes there too).
        let s = 1e8;
        let (sim, r) = rates_of(&|p, i| p.s[i] = [s, 0.0, 0.0]);
        assert_uniform_radial_push(&sim, &r, s);
        // A shear S_rz = k r, odd in r as symmetry demands: the axial divergence
        // d S_rz/dr + S_rz/r = 2 k at every ring, the innermost included (the
        // axial hoop force must not fade there: it is half of the shear's push).
        let k = 1e11;
        let (_, r) = rates_of(&|p, i| p.s[i] = [0.0, 0.0, k * p.x[i]]);
        let want = 2.0 * k / 2710.0;
        for ring in 0..15 {
            let c = 10 * 20 + ring;
            assert!(
                (r[c].ay / want - 1.0).abs() < 0.01,
                "a_z at ring {ring}: {} vs {want}",
                r[c].ay
            );
            assert!(r[c].ax.abs() < 1e-6 * want, "a_r at ring {ring}: {}", r[c].ax);
        }
        assert!(Simulation::new(
            Particles::lattice(3, 3, dx, 0.0, 0.0, 2710.0),
            dx,
            solid(),
            axisymmetric()
        )
        .is_err());
    }

    /// 20 rings by 21 layers at rest (1 mm apart), `set` on each particle, and
    /// their rates with the solver's own axis ghosts and lists (each pair once,
    /// from its lower index).
    fn ring_block_rates(settings: Settings, set: &dyn Fn(&mut Particles, usize)) -> (Simulation, Vec<Rates>) {
        let dx = 1e-3;
        let mut p = Particles::rings(20, 21, dx, 0.0, 2710.0);
        for i in 0..p.len() {
            set(&mut p, i);
        }
        let sim = Simulation::new(p, dx, solid(), settings).unwrap();
        let r = sim.rates_at(&sim.evaluation(sim.particles.clone()));
        (sim, r)
    }

    /// The uniform deviator S_rr = s (S_zz = 0, so S_tt = -s) of a 20-ring,
    /// 21-layer block pushes the middle layer's first 15 rings out by
    /// (sigma_rr - sigma_tt)/(rho r) = 2s/(rho r) within 1%, and not along the
    /// axis: the axis mirrors complete the inner rings' kernels, so the
    /// uniform field's pair sum vanishes there too.
    fn assert_uniform_radial_push(sim: &Simulation, r: &[Rates], s: f64) {
        for ring in 0..15 {
            let c = 10 * 20 + ring;
            let want = 2.0 * s / (2710.0 * sim.particles.x[c]);
            assert!(
                (r[c].ax / want - 1.0).abs() < 0.01,
                "a_r at ring {ring}: {} vs {want}",
                r[c].ax
            );
            assert!(r[c].ay.abs() < 1e-6 * want, "a_z at ring {ring}: {}", r[c].ay);
        }
    }

    /// 12 rings by 14 layers in a disordered state: positions jittered by up
    /// to 0.15 dx, velocities up to 60 m/s, deviators up to 0.3 GPa, densities
    /// up to 2% off, from a fixed hash (the same state every run), with the
    /// viscosity and the artificial stress on; the axis ghosts complete it.
    fn disordered_rings(axial_form: AxialForm, boost: f64) -> (Simulation, Vec<Rates>) {
        let dx = 1e-3;
        let mut p = Particles::rings(12, 14, dx, 0.0, 2710.0);
        // A reproducible value in [-1, 1) for particle i and channel k.
        let u = |i: usize, k: u64| {
            let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ k.wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z ^= z >> 31;
            z = z.wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 29;
            (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        for i in 0..p.len() {
            p.x[i] += 0.15 * dx * u(i, 1);
            p.y[i] += 0.15 * dx * u(i, 2);
            p.vx[i] = 60.0 * u(i, 3);
            p.vy[i] = 60.0 * u(i, 4) + boost;
            p.rho[i] *= 1.0 + 0.02 * u(i, 5);
            p.s[i] = [3e8 * u(i, 6), 3e8 * u(i, 7), 3e8 * u(i, 8)];
        }
        let settings = Settings {
            alpha: 1.0,
            beta: 2.0,
            artificial_stress: 0.3,
            axial_form,
            ..axisymmetric()
        };
        let sim = Simulation::new(p, dx, solid(), settings).unwrap();
        let r = sim.rates_at(&sim.evaluation(sim.particles.clone()));
        (sim, r)
    }

    #[test]
    fn the_ring_symmetric_axial_row_conserves_axial_momentum_in_any_frame() {
        // docs/sph.md, Options that are not the default: the default
        // row's pair forces M_i m_j and M_j m_i differ, so a disordered state's
        // pair sums move axial momentum, and its energy partner (weighted by
        // r_j/r_i) changes with an axial boost. The ring-symmetric row does
        // neither, and both conserve the total energy exactly.
        for form in [AxialForm::HoopSource, AxialForm::RingSymmetric] {
            let (sim, r) = disordered_rings(form, 0.0);
            let p = &sim.particles;
            let (mut pz, mut scale, mut power, mut power_scale) = (0.0, 0.0, 0.0, 0.0);
            for (i, ri) in r.iter().enumerate().take(p.len()) {
                pz += p.mass[i] * ri.ay;
                scale += (p.mass[i] * ri.ay).abs();
                let kinetic = p.mass[i] * (p.vx[i] * ri.ax + p.vy[i] * ri.ay);
                power += kinetic + p.mass[i] * ri.de;
                power_scale += kinetic.abs();
            }
            assert!(scale > 0.0 && power_scale > 0.0);
            assert!(
                power.abs() < 1e-11 * power_scale,
                "{form:?}: total power {power:e} W of {power_scale:e}"
            );
            if form == AxialForm::RingSymmetric {
                assert!(pz.abs() < 1e-12 * scale, "{form:?}: sum M a_z = {pz:e} N of {scale:e}");
            } else {
                assert!(pz.abs() > 1e-4 * scale, "{form:?}: sum M a_z = {pz:e} N of {scale:e}");
            }
            // Every particle's energy rate under a 2 km/s axial boost.
            let (_, boosted) = disordered_rings(form, 2000.0);
            let worst = (0..p.len())
                .map(|i| (boosted[i].de - r[i].de).abs() / r[i].de.abs().max(1.0))
                .fold(0.0, f64::max);
            if form == AxialForm::RingSymmetric {
                assert!(
                    worst < 1e-9,
                    "{form:?}: de changed by {worst:e} of itself under the boost"
                );
            } else {
                assert!(worst > 1e-2, "{form:?}: de changed by only {worst:e} under the boost");
            }
            // The forces themselves do not see the boost in either form.
            for i in 0..p.len() {
                assert!((boosted[i].ay - r[i].ay).abs() <= 1e-9 * r[i].ay.abs().max(1.0));
            }
        }
    }

    #[test]
    fn the_booked_viscous_heating_is_the_viscous_forces_power_in_both_axial_forms() {
        // The viscous heating a run reports (Energies::viscous) is the rate
        // sum M_i de_visc_i; it must equal the power the viscous forces take
        // from the motion, -sum M_i v_i . a_visc_i, with a_visc the rates'
        // change when the viscosity is switched off. The ring form's first
        // booking left the ring weights out of the interior pairs and
        // reported 22 MJ of viscous heating in an 11 kJ shot.
        for form in [AxialForm::HoopSource, AxialForm::RingSymmetric] {
            for boost in [0.0, 2000.0] {
                let (sim, r) = disordered_rings(form, boost);
                let inviscid = Settings {
                    alpha: 0.0,
                    beta: 0.0,
                    ..sim.settings
                };
                let dry = Simulation::new(sim.particles.clone(), 1e-3, solid(), inviscid).unwrap();
                let r0 = dry.rates_at(&dry.evaluation(dry.particles.clone()));
                let p = &sim.particles;
                let (mut booked, mut power, mut scale) = (0.0, 0.0, 0.0);
                for i in 0..p.len() {
                    booked += p.mass[i] * r[i].de_visc;
                    let w = p.mass[i] * (p.vx[i] * (r[i].ax - r0[i].ax) + p.vy[i] * (r[i].ay - r0[i].ay));
                    power -= w;
                    scale += w.abs();
                    assert_eq!(r0[i].de_visc, 0.0);
                }
                assert!(booked > 0.0, "{form:?}, boost {boost}: booked {booked:e} W");
                assert!(
                    (booked - power).abs() < 1e-9 * scale,
                    "{form:?}, boost {boost}: booked {booked:e} W against the viscous power {power:e} W (scale {scale:e})"
                );
            }
        }
    }

    #[test]
    fn the_ring_symmetric_axial_row_reproduces_linear_stresses_but_ring_0s_shear() {
        let settings = Settings {
            axial_form: AxialForm::RingSymmetric,
            ..axisymmetric()
        };
        let rates_of = |set: &dyn Fn(&mut Particles, usize)| ring_block_rates(settings, set);
        // S_zz = k z (S_rr = 0, so S_tt = -k z): a_z = k/rho at every ring, the
        // innermost too, and no radial push from it.
        let k = 1e11;
        let (_, r) = rates_of(&|p, i| p.s[i] = [0.0, k * p.y[i], 0.0]);
        for ring in 0..15 {
            let c = 10 * 20 + ring;
            let ratio = r[c].ay / (k / 2710.0);
            assert!((ratio - 1.0).abs() < 0.015, "a_z at ring {ring}: {ratio} of k/rho");
        }
        // S_rz = k r: the divergence 2k/rho, met within 1.5% from the third ring
        // out, 2% short at the second and 27% short at the innermost, where
        // sum_j V_j r_j dW/dr falls short of r_i: the documented limit of this
        // form (the default's hoop source is within 1% there).
        let (_, r) = rates_of(&|p, i| p.s[i] = [0.0, 0.0, k * p.x[i]]);
        let want = 2.0 * k / 2710.0;
        let ratio = |ring: usize| r[10 * 20 + ring].ay / want;
        assert!(
            (0.70..0.76).contains(&ratio(0)),
            "a_z at ring 0: {} of 2k/rho",
            ratio(0)
        );
        assert!((ratio(1) - 1.0).abs() < 0.03, "a_z at ring 1: {} of 2k/rho", ratio(1));
        for ring in 2..15 {
            assert!(
                (ratio(ring) - 1.0).abs() < 0.015,
                "a_z at ring {ring}: {} of 2k/rho",
                ratio(ring)
            );
        }
        // The radial row is the default's: a uniform S_rr = s pushes out by
        // 2s/(rho r) and not along the axis.
        let s = 1e8;
        let (sim, r) = rates_of(&|p, i| p.s[i] = [s, 0.0, 0.0]);
        assert_uniform_radial_push(&sim, &r, s);
    }

    #[test]
    fn the_artificial_stress_equals_the_rotation_to_principal_axes() {
        // Against the textbook form: rotate by theta = atan2(2 sxy, sxx - syy)/2,
        // act on the tensile principal stresses, rotate back.
        let textbook = |eps: f64, sg: [f64; 3], rho: f64| {
            let (sxx, syy, sxy) = (sg[0], sg[1], sg[2]);
            let (sn, cs) = (0.5 * (2.0 * sxy).atan2(sxx - syy)).sin_cos();
            let s1 = cs * cs * sxx + 2.0 * cs * sn * sxy + sn * sn * syy;
            let s2 = sn * sn * sxx - 2.0 * cs * sn * sxy + cs * cs * syy;
            let r1 = if s1 > 0.0 { -eps * s1 / (rho * rho) } else { 0.0 };
            let r2 = if s2 > 0.0 { -eps * s2 / (rho * rho) } else { 0.0 };
            [
                cs * cs * r1 + sn * sn * r2,
                sn * sn * r1 + cs * cs * r2,
                cs * sn * (r1 - r2),
            ]
        };
        let values = [-3e9, -1e8, -1.0, 0.0, 2.5e7, 4e8, 1e9];
        for &a in &values {
            for &b in &values {
                for &c in &values {
                    let sg = [a, b, c];
                    let got = artificial_stress(0.3, sg, 2710.0);
                    let want = textbook(0.3, sg, 2710.0);
                    // Both round the principal stresses to an ulp of the
                    // largest component, which sets the scale of the error.
                    let scale = 0.3 * sg.iter().fold(0.0_f64, |m, v| m.max(v.abs())) / (2710.0 * 2710.0);
                    for k in 0..3 {
                        assert!((got[k] - want[k]).abs() <= 1e-14 * scale, "{sg:?}: {got:?} vs {want:?}");
                    }
                }
            }
        }
        assert_eq!(artificial_stress(0.0, [1e9, 1e9, 1e9], 2710.0), [0.0; 3]);
    }

    #[test]
    fn density_diffusion_is_the_laplacian_of_the_density_and_conserves_it() {
        // A lattice at rest with a quadratic density rho0 (1 + a |x - x_c|^2):
        // its Laplacian is 4 a rho0 everywhere, so delta-SPH's rate at an
        // interior particle is delta h c0 4 a rho0 (Brookshaw's SPH Laplacian,
        // second order on a lattice), and sum_i V_i drho_i is 0 (each pair's
        // flux is antisymmetric). Uniform density feels nothing.
        let (dx, rho0, a, delta) = (1e-3, 2710.0, 100.0, 0.1);
        let c = 10 * 21 + 10;
        let rates_for = |quadratic: bool, delta: f64| {
            let mut p = Particles::lattice(21, 21, dx, 0.0, 0.0, rho0);
            let (xc, yc) = (p.x[c], p.y[c]);
            if quadratic {
                for i in 0..p.len() {
                    p.rho[i] = rho0 * (1.0 + a * ((p.x[i] - xc).powi(2) + (p.y[i] - yc).powi(2)));
                }
            }
            let settings = Settings {
                density_diffusion: delta,
                ..Default::default()
            };
            let sim = Simulation::new(p, dx, solid(), settings).unwrap();
            let n = sim.particles.len();
            let nb = Neighbours::build_forward(&sim.particles.x, &sim.particles.y, sim.kernel.support(), 1, n);
            let r = sim.rates(&sim.particles, &nb, n, &[], (0.0, 0.0));
            let p = &sim.particles;
            let net: f64 = (0..p.len()).map(|i| p.mass[i] / p.rho[i] * r[i].drho).sum();
            let scale: f64 = (0..p.len()).map(|i| (p.mass[i] / p.rho[i] * r[i].drho).abs()).sum();
            (r[c].drho, net, scale, sim.h())
        };
        let c0 = (67.5e9_f64 / rho0).sqrt();
        let (got, net, scale, h) = rates_for(true, delta);
        let want = delta * h * c0 * 4.0 * a * rho0;
        assert!((got / want - 1.0).abs() < 0.02, "drho {got} against {want}");
        assert!(net.abs() < 1e-12 * scale, "net {net} of {scale}");
        assert_eq!(rates_for(true, 0.0).0, 0.0);
        assert_eq!(rates_for(false, delta).0, 0.0);
        // Validated: a fraction in [0, 1].
        for bad in [-0.1, 1.5, f64::NAN] {
            let s = Settings {
                density_diffusion: bad,
                ..Default::default()
            };
            assert!(s.validate().unwrap_err().to_string().contains("density diffusion"));
        }
    }

    #[test]
    fn the_discrete_operators_reproduce_linear_fields() {
        // Interior particle of a lattice: a linear velocity gives its gradient,
        // and a linear stress gives its divergence over the density.
        let dx = 1e-3;
        let mut p = Particles::lattice(21, 21, dx, 0.0, 0.0, 2710.0);
        let (a, b) = (1e3, 1e12);
        for i in 0..p.len() {
            p.vx[i] = a * p.x[i];
            p.s[i] = [b * p.x[i], 0.0, 0.0];
        }
        let sim = Simulation::new(
            p,
            dx,
            solid(),
            Settings {
                alpha: 0.0,
                beta: 0.0,
                artificial_stress: 0.0,
                ..Default::default()
            },
        )
        .unwrap();
        let n = sim.particles.len();
        let nb = Neighbours::build_forward(&sim.particles.x, &sim.particles.y, sim.kernel.support(), 1, n);
        let r = sim.rates(&sim.particles, &nb, n, &[], (0.0, 0.0));
        let c = 10 * 21 + 10;
        let g = r[c].grad_v;
        assert!(
            (g[0][0] / a - 1.0).abs() < 0.02 && g[1][1].abs() < 1e-9 * a && g[0][1].abs() < 1e-9 * a,
            "{g:?}"
        );
        assert!((r[c].drho / (-2710.0 * a) - 1.0).abs() < 0.02, "drho {}", r[c].drho);
        assert!(
            (r[c].ax / (b / 2710.0) - 1.0).abs() < 0.02,
            "ax {} vs {}",
            r[c].ax,
            b / 2710.0
        );
    }
}
