//! Ghost particles: periodic copies, mirror images across the axis, and
//! wall images across the punch's face.

use super::{particles::*, settings::*, simulation::*};

/// A ghost particle: a copy shifted by dy across the periodic edge, the
/// mirror image across the axis, or across the punch's face.
#[derive(Debug, Clone, Copy)]
pub(super) enum Ghost {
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
    pub(super) fn wall(self) -> WallKind {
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
pub(super) enum WallKind {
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
pub(super) fn wall_kinds(n: usize, map: &[(usize, Ghost)]) -> Vec<WallKind> {
    std::iter::repeat_n(WallKind::None, n)
        .chain(map.iter().map(|(_, g)| g.wall()))
        .collect()
}

/// The deviator (S_rr, S_zz, S_rz) mirrored across the plane of unit normal n
/// in (r, z): Q S Q with Q = I - 2 n n^T (the hoop part is unchanged, as the
/// in-plane trace is). For n = (0, 1) it is (S_rr, S_zz, -S_rz).
pub(super) fn mirror_stress(s: [f64; 3], n: [f64; 2]) -> [f64; 3] {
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

impl Simulation {
    /// Which particles get ghosts, and how: a shift across the periodic edge
    /// (dy), a mirror across the axis, or a mirror across the punch's face.
    /// Chosen once per step, so both evaluations of the step see the same ghosts.
    pub(super) fn ghost_map(&self, p: &Particles) -> Vec<(usize, Ghost)> {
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
    /// copied: the ghosts are appended to their columns, and the first `p.len()` entries of
    /// the result are the particles unchanged.
    pub(super) fn with_ghosts(&self, p: Particles, map: &[(usize, Ghost)], punch: (f64, f64)) -> Particles {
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
}
