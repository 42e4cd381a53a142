//! The particles' state (structure of arrays), their boundary flags, and the
//! energy bookkeeping.

use crate::sph::strength::Deviator;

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
    pub(super) fn prefix_with_room(&self, n: usize, extra: usize) -> Particles {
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
    pub(super) fn truncate(&mut self, n: usize) {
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
    pub(super) fn reserve(&mut self, extra: usize) {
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
    pub(super) fn push_ghost(&mut self, i: usize, state: [f64; 4], mass: f64, s: [f64; 3]) {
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
