//! The pair loop: per-particle records, Monaghan's viscosity and artificial
//! stress, and the fixed-block sums that keep results independent of the
//! thread count.

use super::{ghosts::*, rates::*};
use crate::sph::kernel::CubicSpline;
use crate::sph::neighbours::Neighbours;
use crate::sph::nose_surface::NoseSurface;

/// How many interleaved sets of particles the pair sums are split into, each
/// with its own buffer (fixed, so results do not depend on the thread count).
pub(super) const CHUNKS: usize = 4;

/// What the pair loop needs of each particle, computed once per evaluation,
/// its position, velocity and density included: a partner's whole state is
/// one record (two cache lines), read with one bounds check, not seven.
#[derive(Debug, Clone, Copy)]
#[repr(align(64))]
pub(super) struct Pre {
    /// Position (m), velocity (m/s) and density (kg/m^3), copied from the particles.
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) vx: f64,
    pub(super) vy: f64,
    pub(super) rho: f64,
    /// Pressure (Pa).
    pub(super) p: f64,
    pub(super) s: [f64; 3],
    pub(super) r: [f64; 3],
    pub(super) c: f64,
    pub(super) mu: f64,
    pub(super) vol: f64,
    /// 1/|r| in axisymmetry (the pair work's r_j/r_i without a division per pair).
    pub(super) inv_r: f64,
    /// The ring's mass over 2 pi, M/(2 pi) (kg/rad), for the ring-symmetric axial row.
    pub(super) ring: f64,
}

/// Monaghan's (2000) artificial stress for stress sigma = (xx, yy, xy) (Pa)
/// at density rho, divided by rho^2: -eps sigma_k/rho^2 on each tensile
/// principal stress sigma_k, rotated back to x-y.
///
/// The principal axes come without trigonometry: with the principal angle
/// theta = atan2(2 sxy, sxx - syy)/2, cos 2 theta = d/R and sin 2 theta = sxy/R
/// (d = (sxx - syy)/2, R = |(d, sxy)|); theta = 0 when the stress is isotropic.
pub(super) fn artificial_stress(eps: f64, sigma: [f64; 3], rho: f64) -> [f64; 3] {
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
pub(super) fn block_pair_sums<const K: usize>(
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
pub(super) fn block_sums<T: Clone + Send + Sync>(
    n: usize,
    nb: &Neighbours,
    threads: usize,
    zero: T,
    particle: impl Fn(usize, &mut [T], usize) + Sync,
    add: impl Fn(&mut T, &T) + Sync,
) -> Vec<T> {
    let per = n.div_ceil(CHUNKS);
    let blocks: Vec<(usize, Vec<T>)> = crate::threads::map(CHUNKS, threads.min(CHUNKS), |c| {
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
    // parallel over the particles.
    crate::threads::map(n, threads, |i| {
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
pub(super) struct PairSums<'a> {
    pub(super) pre: &'a [Pre],
    pub(super) nb: &'a Neighbours,
    /// The real particles (the rest of `pre` are ghosts).
    pub(super) n: usize,
    pub(super) walls: &'a [WallKind],
    pub(super) kernel: CubicSpline,
    pub(super) nose: Option<&'a NoseSurface>,
    pub(super) face_y: f64,
    pub(super) wall_v: f64,
    pub(super) alpha: f64,
    pub(super) beta: f64,
    pub(super) h: f64,
    pub(super) inv_w_dx: f64,
    /// delta-SPH's 2 delta h c0 (m^2/s).
    pub(super) diffuse: f64,
    pub(super) flat_face: bool,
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
pub(super) fn pair_particle<const AXI: bool, const RING: bool, const DIFFUSE: bool, const WALLS: bool>(
    c: &PairSums,
    i: usize,
    acc: &mut [Rates],
    base: usize,
) {
    let p_i = &c.pre[i];
    // i's own sums stay in registers through its list (a store to
    // acc[j] could alias acc[i] for all the compiler knows) and are
    // added to what earlier particles gave it once, at the end.
    let mut own = Rates::default();
    // The nose's outward normal at i's nearest point, found at i's
    // first pair with a nose image.
    let mut nose_normal: Option<[f64; 2]> = None;
    for &j in c.nb.of(i) {
        let j = j as usize;
        let real = j < c.n;
        debug_assert!(
            !real || j > i,
            "a forward list holds each pair once, from its lower index"
        );
        let p_j = &c.pre[j];
        let Some(t) = pair_terms::<RING, WALLS>(c, p_i, p_j, j, &mut nose_normal) else {
            continue;
        };
        add_own_share::<AXI, RING, DIFFUSE>(&mut own, c, p_i, p_j, &t);
        if real {
            add_partner_share::<AXI, RING, DIFFUSE>(&mut acc[j - base], c, p_i, p_j, &t);
        }
    }
    acc[i - base].add(&own);
}

/// What one pair (i, j) gives both particles: the kernel gradient, the
/// relative velocity, the viscosity and the force products, projected on
/// the wall's normal when j is a curved wall's image.
#[derive(Debug, Clone, Copy)]
struct PairTerms {
    /// grad_i W_ij (1/m^4 in plane strain) and dW/dr / r.
    gx: f64,
    gy: f64,
    dw: f64,
    /// v_i - v_j (m/s) and (v_i - v_j) . grad_i W_ij.
    vx: f64,
    vy: f64,
    vg: f64,
    /// Monaghan's Pi_ij.
    pi: f64,
    /// The pair force per unit mass product along grad_i W (the default form).
    fx: f64,
    fy: f64,
    /// The ring-symmetric axial row's accelerations of i (x, y) and j (y).
    aix: f64,
    aiy: f64,
    ajy: f64,
    /// The viscous push's weights for i (x, y) and j's axial row weight.
    vgx: f64,
    vgy: f64,
    visc_jy: f64,
    kind: WallKind,
}

/// The terms of the pair (i, j), or None for coincident particles.
#[inline(always)]
fn pair_terms<const RING: bool, const WALLS: bool>(
    c: &PairSums,
    p_i: &Pre,
    p_j: &Pre,
    j: usize,
    nose_normal: &mut Option<[f64; 2]>,
) -> Option<PairTerms> {
    let (si, sj, ri, rj) = (p_i.s, p_j.s, p_i.r, p_j.r);
    let (dx, dy) = (p_i.x - p_j.x, p_i.y - p_j.y);
    let dist = (dx * dx + dy * dy).sqrt();
    if dist == 0.0 {
        return None;
    }
    let kernel = c.kernel;
    let dw = kernel.dw_dr(dist) / dist;
    let (gx, gy) = (dw * dx, dw * dy);
    let (vx, vy) = (p_i.vx - p_j.vx, p_i.vy - p_j.vy);
    let vdotx = vx * dx + vy * dy;
    let pi = monaghan(c.alpha, c.beta, c.h, vdotx, dist, p_i.c + p_j.c, p_i.rho + p_j.rho);
    // Computed for every pair (zero artificial stresses then add
    // zero): whether a pair has one varies too often to branch on.
    let f4 = (kernel.w(dist) * c.inv_w_dx).powi(4);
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
        let (inv_ri, inv_rj) = (p_i.inv_r, p_j.inv_r);
        let mean_inv_r = 0.5 * (inv_ri + inv_rj);
        let sxy = (si[2] + f4 * ri[2]) * inv_ri + (sj[2] + f4 * rj[2]) * inv_rj;
        let syy = (si[1] + f4 * ri[1]) * inv_ri + (sj[1] + f4 * rj[1]) * inv_rj - pi * mean_inv_r;
        let fz = sxy * gx + syy * gy;
        (aix, aiy, ajy) = (p_j.mu * fx, p_j.ring * fz, -p_i.ring * fz);
        (visc_iy, visc_jy) = (p_j.ring * mean_inv_r, p_i.ring * mean_inv_r);
    }
    let kind = if WALLS {
        c.walls.get(j).copied().unwrap_or(WallKind::None)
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
    // default form (applied with mu below), the ring weights in the
    // ring-symmetric axial row.
    let (mut vgx, mut vgy) = if RING { (p_j.mu * gx, visc_iy * gy) } else { (gx, gy) };
    if kind == WallKind::Nose || (kind == WallKind::Side && !c.flat_face) {
        let [nx, ny] = if kind == WallKind::Side {
            [1.0, 0.0]
        } else {
            *nose_normal.get_or_insert_with(|| match c.nose {
                Some(nose) => nose.contact(p_i.x, p_i.y - c.face_y).normal,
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
    Some(PairTerms {
        gx,
        gy,
        dw,
        vx,
        vy,
        vg,
        pi,
        fx,
        fy,
        aix,
        aiy,
        ajy,
        vgx,
        vgy,
        visc_jy,
        kind,
    })
}

/// Adds i's share of the pair (i, j) to i's sums `r`.
#[inline(always)]
fn add_own_share<const AXI: bool, const RING: bool, const DIFFUSE: bool>(
    r: &mut Rates,
    c: &PairSums,
    p_i: &Pre,
    p_j: &Pre,
    t: &PairTerms,
) {
    let PairTerms {
        gx,
        gy,
        dw,
        vx,
        vy,
        vg,
        pi,
        fx,
        fy,
        aix,
        aiy,
        vgx,
        vgy,
        kind,
        ..
    } = *t;
    let (mj, vol_j) = (p_j.mu, p_j.vol);
    // The exact partner of the momentum equation: the pair's work
    // (v_i - (r_j/r_i) v_j) . F, half to each particle; r_j/r_i = 1 in
    // plane strain (|r| for the axis mirrors) and in the ring-symmetric
    // axial row, whose forces balance.
    let ratio = if AXI { p_j.x.abs() * p_i.inv_r } else { 1.0 };
    let ratio_y = if RING { 1.0 } else { ratio };
    let (wx, wy) = (p_i.vx - ratio * p_j.vx, p_i.vy - ratio_y * p_j.vy);
    if RING {
        r.ax += aix;
        r.ay += aiy;
    } else {
        r.ax += mj * fx;
        r.ay += mj * fy;
    }
    r.drho += mj * vg;
    if DIFFUSE {
        r.drho += c.diffuse * (p_i.rho - p_j.rho) * dw * vol_j;
    }
    let wall = kind != WallKind::None;
    if wall {
        r.ay_wall += if RING { aiy } else { mj * fy };
    }
    // A wall ghost stands for the rigid projectile, which takes
    // the reaction at its own velocity (0, V): the whole work
    // relative to it, (v_i - V) . F, is i's, so particle,
    // projectile and heat conserve energy. Along a curved nose F
    // is the normal push only (above): the images' tangential push
    // would heat the fast-sliding particles, and half the pair's
    // work, as between two particles, would leave the balance
    // short (docs/sph.md).
    // Selects, not branches, so the common pair pays nothing.
    let (ex, ey) = if wall { (p_i.vx, p_i.vy - c.wall_v) } else { (wx, wy) };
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

/// Adds the real partner j's share of the pair (i, j) to j's sums `r`: the
/// force -F, v_ji = -v_ij, grad_j W = -g, and its own work
/// (v_j - (r_i/r_j) v_i) . (-F).
#[inline(always)]
fn add_partner_share<const AXI: bool, const RING: bool, const DIFFUSE: bool>(
    r: &mut Rates,
    c: &PairSums,
    p_i: &Pre,
    p_j: &Pre,
    t: &PairTerms,
) {
    let PairTerms {
        gx,
        gy,
        dw,
        vx,
        vy,
        vg,
        pi,
        fx,
        fy,
        ajy,
        visc_jy,
        ..
    } = *t;
    let (mi, vol_i) = (p_i.mu, p_i.vol);
    let ratio_j = if AXI { p_i.x * p_j.inv_r } else { 1.0 };
    let ratio_jy = if RING { 1.0 } else { ratio_j };
    let (ux, uy) = (p_j.vx - ratio_j * p_i.vx, p_j.vy - ratio_jy * p_i.vy);
    r.ax -= mi * fx;
    r.ay += if RING { ajy } else { -mi * fy };
    r.drho += mi * vg;
    if DIFFUSE {
        r.drho -= c.diffuse * (p_i.rho - p_j.rho) * dw * vol_i;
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

/// Monaghan's artificial viscosity Pi_ij = (-alpha c_bar mu + beta mu^2)/rho_bar
/// with mu = h v.x/(r^2 + 0.01 h^2), over one division, for an approaching pair
/// (v.x < 0); a receding one (v.x >= 0) has none, and gets zero here: v.x is
/// clamped to 0, not branched on, because its sign changes from pair to pair
/// and a mispredicted branch costs more than the division. `c_sum` and
/// `rho_sum` are c_i + c_j and rho_i + rho_j.
#[inline(always)]
pub(super) fn monaghan(alpha: f64, beta: f64, h: f64, vdotx: f64, dist: f64, c_sum: f64, rho_sum: f64) -> f64 {
    let hv = h * vdotx.min(0.0);
    let d2 = dist * dist + 0.01 * h * h;
    (-alpha * 0.5 * c_sum * hv * d2 + beta * hv * hv) / (d2 * d2 * (0.5 * rho_sum))
}
