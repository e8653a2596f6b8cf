//! Impact maps (documented in the crate docs, section "Impact maps").

use nalgebra::{SMatrix, SVector};

use crate::dynamics::{Locks, Trig};
use crate::kinematics::Point;
use crate::model::Model;

/// Velocities with the stance foot's arc centre free: (ẋ_C, ẏ_C) and q̇.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreeVelocity {
    /// Velocity of the stance foot's arc centre C \[m/s\].
    pub centre: Point,
    /// Link angular velocities \[rad/s\].
    pub qd: [f64; 4],
}

impl FreeVelocity {
    /// The free velocity of a rolling state (C moves with −R φ̇₁, 0).
    pub fn rolling(model: &Model, qd: &[f64; 4]) -> FreeVelocity {
        FreeVelocity {
            centre: [-model.radius * qd[0], 0.0],
            qd: *qd,
        }
    }

    fn to_vector(self) -> SVector<f64, 6> {
        SVector::<f64, 6>::from([
            self.centre[0],
            self.centre[1],
            self.qd[0],
            self.qd[1],
            self.qd[2],
            self.qd[3],
        ])
    }

    fn from_slice(v: &[f64]) -> FreeVelocity {
        FreeVelocity {
            centre: [v[0], v[1]],
            qd: [v[2], v[3], v[4], v[5]],
        }
    }
}

/// Result of a heel strike, before the legs swap roles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeelStrikeImpact {
    /// Post-impact free velocity (old labelling: index 0/1 still the old stance leg).
    pub post: FreeVelocity,
    /// Impulse of the ground on the new stance foot [N·s]: (along, normal to the slope).
    pub contact_impulse: Point,
    /// Vertical velocity of the old stance foot's contact material point after the
    /// impact \[m/s\]; negative means it would move into the ground (`NoLiftOff`).
    pub old_contact_vertical_velocity: f64,
    /// Kinetic energy lost \[J\] (≥ 0).
    pub energy_loss: f64,
}

/// Result of a knee-stop impact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KneeStopImpact {
    /// Post-impact segment rates (the stance contact keeps rolling).
    pub qd: [f64; 4],
    /// Ground impulse on the stance foot [N·s] (along, normal); a negative normal
    /// component means the ground had to pull (model §4: counted and reported).
    pub contact_impulse: Point,
    /// Knee impulses [N·s·m] (stance, swing), zero for a knee not constrained.
    pub knee_impulse: [f64; 2],
    /// Kinetic energy lost \[J\] (≥ 0).
    pub energy_loss: f64,
}

/// A velocity constraint row in free coordinates.
type Row = [f64; 6];

impl Model {
    /// Extended (free-base) 6×6 mass matrix at q.
    pub fn free_mass_matrix(&self, q: &[f64; 4]) -> [[f64; 6]; 6] {
        let t = Trig::new(q);
        let mut me = [[0.0; 6]; 6];
        me[0][0] = self.total_mass;
        me[1][1] = self.total_mass;
        for i in 0..4 {
            me[0][2 + i] = self.b[i] * t.c[i];
            me[2 + i][0] = me[0][2 + i];
            me[1][2 + i] = self.b[i] * t.s[i];
            me[2 + i][1] = me[1][2 + i];
            for k in 0..4 {
                let cik = t.c[i] * t.c[k] + t.s[i] * t.s[k];
                me[2 + i][2 + k] = self.a[i][k] * cik;
            }
            me[2 + i][2 + i] += self.inertia[i];
        }
        me
    }

    /// Kinetic energy of a free velocity \[J\].
    pub fn free_kinetic_energy(&self, q: &[f64; 4], v: &FreeVelocity) -> f64 {
        let me = self.free_mass_matrix(q);
        let u = v.to_vector();
        let mut t = 0.0;
        for i in 0..6 {
            for k in 0..6 {
                t += u[i] * me[i][k] * u[k];
            }
        }
        0.5 * t
    }

    /// Angular momentum about `about` (global slope coordinates) of the whole walker
    /// moving with free velocity `v`, the stance arc centre at global x `centre_x`
    /// [kg·m²/s], counter-clockwise positive.
    pub fn angular_momentum(
        &self,
        q: &[f64; 4],
        centre_x: f64,
        v: &FreeVelocity,
        about: Point,
    ) -> f64 {
        let t = Trig::new(q);
        let mut total = 0.0;
        for p in &self.points {
            let mut pos = [centre_x, self.radius];
            let mut vel = v.centre;
            for i in 0..4 {
                pos[0] += p.coeff[i] * t.s[i];
                pos[1] -= p.coeff[i] * t.c[i];
                vel[0] += p.coeff[i] * t.c[i] * v.qd[i];
                vel[1] += p.coeff[i] * t.s[i] * v.qd[i];
            }
            let r = [pos[0] - about[0], pos[1] - about[1]];
            total += p.mass * (r[0] * vel[1] - r[1] * vel[0]);
        }
        for i in 0..4 {
            total += self.inertia[i] * v.qd[i];
        }
        total
    }

    fn stance_contact_rows(&self) -> [Row; 2] {
        [
            [1.0, 0.0, self.radius, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        ]
    }

    fn swing_contact_rows(&self, t: &Trig) -> [Row; 2] {
        let d = &self.swing_centre;
        let mut x = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut y = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        for i in 0..4 {
            x[2 + i] = d[i] * t.c[i];
            y[2 + i] = d[i] * t.s[i];
        }
        x[5] += self.radius;
        [x, y]
    }

    fn knee_rows(locks: Locks) -> ([Row; 2], usize) {
        let mut rows = [[0.0; 6]; 2];
        let mut n = 0;
        if locks.stance {
            rows[n] = [0.0, 0.0, -1.0, 1.0, 0.0, 0.0];
            n += 1;
        }
        if locks.swing {
            rows[n] = [0.0, 0.0, 0.0, 0.0, 1.0, -1.0];
            n += 1;
        }
        (rows, n)
    }

    /// Solves Mₑ(u⁺ − u⁻) = CᵀΛ, C u⁺ = 0 for up to four constraint rows.
    fn project(
        &self,
        q: &[f64; 4],
        pre: &FreeVelocity,
        rows: &[Row],
    ) -> Option<(FreeVelocity, [f64; 4])> {
        let me = self.free_mass_matrix(q);
        let mut k = SMatrix::<f64, 10, 10>::zeros();
        let mut rhs = SVector::<f64, 10>::zeros();
        let u = pre.to_vector();
        for i in 0..6 {
            for j in 0..6 {
                k[(i, j)] = me[i][j];
                rhs[i] += me[i][j] * u[j];
            }
        }
        for c in 0..4 {
            if let Some(row) = rows.get(c) {
                for j in 0..6 {
                    k[(j, 6 + c)] = -row[j];
                    k[(6 + c, j)] = row[j];
                }
            } else {
                // Unused multiplier: pin it to zero.
                k[(6 + c, 6 + c)] = 1.0;
            }
        }
        let sol = k.lu().solve(&rhs)?;
        if sol.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let post = FreeVelocity::from_slice(&sol.as_slice()[..6]);
        Some((post, [sol[6], sol[7], sol[8], sol[9]]))
    }

    /// The impact with a contact point held at rest and the knees in `rigid` held rigid:
    /// (post-impact velocity, impulses, kinetic energy lost).
    fn impact(
        &self,
        q: &[f64; 4],
        qd: &[f64; 4],
        contact: [Row; 2],
        rigid: Locks,
    ) -> Option<(FreeVelocity, [f64; 4], f64)> {
        let pre = FreeVelocity::rolling(self, qd);
        let (knees, nk) = Self::knee_rows(rigid);
        let mut rows = [[0.0; 6]; 4];
        rows[..2].copy_from_slice(&contact);
        rows[2..2 + nk].copy_from_slice(&knees[..nk]);
        let (post, lambda) = self.project(q, &pre, &rows[..2 + nk])?;
        let loss = self.free_kinetic_energy(q, &pre) - self.free_kinetic_energy(q, &post);
        Some((post, lambda, loss))
    }

    /// Heel strike of the swing foot (model §4): the new contact material point stops
    /// (no slip, no rebound), the old stance foot receives no impulse, knees in
    /// `rigid` stay rigid. `None` if the impact system is singular.
    pub fn heel_strike(
        &self,
        q: &[f64; 4],
        qd: &[f64; 4],
        rigid: Locks,
    ) -> Option<HeelStrikeImpact> {
        let contact = self.swing_contact_rows(&Trig::new(q));
        let (post, lambda, energy_loss) = self.impact(q, qd, contact, rigid)?;
        Some(HeelStrikeImpact {
            post,
            contact_impulse: [lambda[0], lambda[1]],
            old_contact_vertical_velocity: post.centre[1],
            energy_loss,
        })
    }

    /// Knee-stop impact: the knees in `rigid` (the one reaching its stop, and the other
    /// if it is locked) get κ̇ = 0; the stance foot keeps rolling contact.
    /// `None` if the impact system is singular.
    pub fn knee_stop_impact(
        &self,
        q: &[f64; 4],
        qd: &[f64; 4],
        rigid: Locks,
    ) -> Option<KneeStopImpact> {
        let contact = self.stance_contact_rows();
        let (post, lambda, energy_loss) = self.impact(q, qd, contact, rigid)?;
        let mut knee_impulse = [0.0; 2];
        let mut next = 2;
        if rigid.stance {
            knee_impulse[0] = lambda[next];
            next += 1;
        }
        if rigid.swing {
            knee_impulse[1] = lambda[next];
        }
        Some(KneeStopImpact {
            qd: post.qd,
            contact_impulse: [lambda[0], lambda[1]],
            knee_impulse,
            energy_loss,
        })
    }
}

/// Relabels a post-heel-strike configuration so that the new stance leg comes first:
/// (φ₁, φ₂, φ₃, φ₄) → (φ₄, φ₃, φ₂, φ₁).
pub fn swap_legs(x: &[f64; 4]) -> [f64; 4] {
    [x[3], x[2], x[1], x[0]]
}
