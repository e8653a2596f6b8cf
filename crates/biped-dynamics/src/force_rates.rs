//! Sound bounds on the rates of change of the force guards (the stance foot's normal
//! force, the knee stops' torques) over a box of states, for the grazing screen's
//! proofs ([`crate::integrate::HybridOde::guard_rate_bounds`]).
//!
//! With the torques `u` constant (the torque law declares it between its switches),
//! a force is a smooth function `F(q, q̇)` of the state, and along any path that stays in
//! the box `q ∈ [q_lo, q_hi]`, `q̇ ∈ [v_lo, v_hi]` with `|q_k'| ≤ r_k`, `|q̇_k'| ≤ ρ_k`
//! (the path's own derivatives: on an interpolant `q'` need not equal `q̇`),
//!
//! `|dF/dt| ≤ Σ_k sup|∂F/∂q_k|·r_k + sup|∂F/∂q̇_k|·ρ_k`.
//!
//! The suprema are enclosed by interval arithmetic ([`crate::interval`]) over the box:
//! the accelerations `q̈ = P f` with `P = S (SᵀMS)⁻¹ Sᵀ` (the reduced solve of
//! [`crate::dynamics`]), their partials `∂q̈/∂x = P (∂f/∂x − (∂M/∂x) q̈)`, and from them
//! the partials of the normal force `λ = Σ bᵢ (sin φᵢ q̈ᵢ + cos φᵢ φ̇ᵢ²) + m g cos ε`
//! and of the stop torques (the residual rows `Σ_k M_ik q̈_k − f_i`, i = 1 stance, 2
//! swing). The inverse of the reduced mass matrix over the box is enclosed around the
//! inverse `C` of its midpoint: with `E = I − C·[Mᵣ]` and `e = ‖E‖∞ < 1/2`, every `Mᵣ⁻¹`
//! in the box is `Σ_n Eⁿ C`, so its entries lie within `‖C‖∞·e/(1 − e)` of `C`'s.

use crate::dynamics::{JointTorques, Locks};
use crate::interval::{Iv, taylor_sin_cos};
use crate::model::Model;

type V4 = [Iv; 4];
type M4 = [[Iv; 4]; 4];

const ZERO: Iv = Iv::ZERO;

/// Bounds on `|dF/dt|` of the three force guards, in [`Accelerations`] order
/// (normal force, stance stop torque, swing stop torque); `f64::INFINITY` where none
/// could be proven (a box too wide for the inverse's enclosure, non-finite input). A
/// stop torque of a knee the locks leave free is 0 (its bound is 0).
///
/// [`Accelerations`]: crate::dynamics::Accelerations
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ForceRates {
    pub(crate) normal_force: f64,
    pub(crate) stance_stop_torque: f64,
    pub(crate) swing_stop_torque: f64,
}

impl ForceRates {
    const NONE: ForceRates = ForceRates {
        normal_force: f64::INFINITY,
        stance_stop_torque: f64::INFINITY,
        swing_stop_torque: f64::INFINITY,
    };
}

/// The box's sines and cosines: of the angles and of their pairwise differences.
struct BoxTrig {
    s: V4,
    c: V4,
    /// sin(φᵢ − φ_k), cos(φᵢ − φ_k) (diagonal unused).
    sd: M4,
    cd: M4,
}

impl BoxTrig {
    fn new(q: &V4) -> BoxTrig {
        let mut t = BoxTrig {
            s: [ZERO; 4],
            c: [ZERO; 4],
            sd: [[ZERO; 4]; 4],
            cd: [[ZERO; 4]; 4],
        };
        // An equal interval (a locked knee's thigh and shank) reuses the sines and
        // cosines of the first equal one, of its midpoint, of itself and of its
        // differences: the same bits as computing them again.
        let same = |a: Iv, b: Iv| {
            a.mid().to_bits() == b.mid().to_bits() && a.rad().to_bits() == b.rad().to_bits()
        };
        let canon: [usize; 4] =
            std::array::from_fn(|i| (0..i).find(|&k| same(q[k], q[i])).unwrap_or(i));
        let mut mid = [(0.0, 0.0); 4];
        for i in 0..4 {
            mid[i] = match canon[i] {
                k if k < i => mid[k],
                _ => libm::sincos(q[i].mid()),
            };
        }
        for i in 0..4 {
            (t.s[i], t.c[i]) = match canon[i] {
                k if k < i => (t.s[k], t.c[k]),
                _ => taylor_sin_cos(mid[i].0, mid[i].1, q[i].rad(), 1.2e-16),
            };
            for k in (i + 1)..4 {
                let (a, b) = (canon[i], canon[k]);
                // (a, b) comes before (i, k) in this loop order.
                let (s, c) = if a < b && (a, b) != (i, k) {
                    (t.sd[a][b], t.cd[a][b])
                } else {
                    // Around the exact difference of the midpoints (all of Q_i − Q_k
                    // lies within r_i + r_k of it), its sine and cosine by the
                    // difference formulas from the midpoints' (four values within
                    // 1.2e-16, three roundings: within 1.2e-15).
                    let ((si, ci), (sk, ck)) = (mid[i], mid[k]);
                    let r = (q[i].rad() + q[k].rad()) * (1.0 + 4.0 * f64::EPSILON);
                    taylor_sin_cos(si * ck - ci * sk, ci * ck + si * sk, r, 1.2e-15)
                };
                t.sd[i][k] = s;
                t.sd[k][i] = s.scale(-1.0);
                t.cd[i][k] = c;
                t.cd[k][i] = c;
            }
        }
        t
    }
}

fn dot(a: &V4, b: &V4) -> Iv {
    a[0].mul(b[0])
        .add(a[1].mul(b[1]))
        .add(a[2].mul(b[2]))
        .add(a[3].mul(b[3]))
}

fn sub4(a: &V4, b: &V4) -> V4 {
    [
        a[0].sub(b[0]),
        a[1].sub(b[1]),
        a[2].sub(b[2]),
        a[3].sub(b[3]),
    ]
}

/// Enclosure of `P = S (SᵀMS)⁻¹ Sᵀ` over the interval mass matrix `m` (`map`: full →
/// reduced coordinate, `d` reduced coordinates); `None` if the midpoint is singular or
/// the box too wide (`‖I − C·Mᵣ‖∞ ≥ 1/2`). With `E = I − C·Mᵣ`, `Mᵣ⁻¹ = C + E·C +
/// E²(I − E)⁻¹C`: the first-order part in interval arithmetic, the rest by its norm
/// `e²/(1 − e)·‖C‖∞`.
fn projector(m: &M4, map: &[usize; 4], d: usize) -> Option<M4> {
    let mut mr = [[ZERO; 4]; 4];
    for i in 0..4 {
        for k in 0..4 {
            mr[map[i]][map[k]] = mr[map[i]][map[k]].add(m[i][k]);
        }
    }
    let mut mid = [[0.0; 4]; 4];
    for i in 0..d {
        for k in 0..d {
            mid[i][k] = mr[i][k].mid();
        }
    }
    let c = invert(&mid, d)?;
    let mut ee = [[ZERO; 4]; 4];
    let (mut e, mut norm_c) = (0.0f64, 0.0f64);
    for i in 0..d {
        let (mut row_e, mut row_c) = (0.0, 0.0);
        for j in 0..d {
            let mut x = Iv::point(if i == j { 1.0 } else { 0.0 });
            for k in 0..d {
                x = x.sub(mr[k][j].scale(c[i][k]));
            }
            ee[i][j] = x;
            row_e += x.mag();
            row_c += c[i][j].abs();
        }
        e = e.max(row_e);
        norm_c = norm_c.max(row_c);
    }
    let rest = series_tail(e, norm_c)?;
    let mut inv = [[ZERO; 4]; 4];
    for i in 0..d {
        for j in 0..d {
            let mut x = Iv::point(c[i][j]).widen(rest);
            for k in 0..d {
                x = x.add(ee[i][k].scale(c[k][j]));
            }
            inv[i][j] = x;
        }
    }
    let mut p = [[ZERO; 4]; 4];
    for i in 0..4 {
        for k in 0..4 {
            p[i][k] = inv[map[i]][map[k]];
        }
    }
    Some(p)
}

/// The bound `‖C‖∞·e²/(1 − e)` on the tail `E²(I − E)⁻¹C` of the inverse's series, for
/// `e_sum` = ‖E‖∞ and `norm_c` = ‖C‖∞ as summed (a relative 1e-12 on `e` covers the
/// sums' rounding, another on the tail its own); `None` for e ≥ 1/2 or a NaN (the box is
/// too wide for the enclosure) or a ‖C‖∞ that is not finite.
fn series_tail(e_sum: f64, norm_c: f64) -> Option<f64> {
    let e = e_sum * (1.0 + 1e-12);
    // Written negated on purpose: a NaN must also give no enclosure.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(e < 0.5) || !norm_c.is_finite() {
        return None;
    }
    Some(norm_c * e * e / (1.0 - e) * (1.0 + 1e-12))
}

/// Gauss–Jordan inverse (partial pivoting) of the leading `d`×`d` block; any
/// approximation serves (the enclosure checks it), `None` on a zero pivot.
fn invert(a: &[[f64; 4]; 4], d: usize) -> Option<[[f64; 4]; 4]> {
    let mut m = *a;
    let mut inv = [[0.0; 4]; 4];
    for (i, row) in inv.iter_mut().enumerate().take(d) {
        row[i] = 1.0;
    }
    for col in 0..d {
        let piv = (col..d).max_by(|&x, &y| m[x][col].abs().total_cmp(&m[y][col].abs()))?;
        // Written negated on purpose: a NaN pivot must also be rejected.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(m[piv][col].abs() > 0.0) {
            return None;
        }
        m.swap(col, piv);
        inv.swap(col, piv);
        let r = 1.0 / m[col][col];
        for k in 0..d {
            m[col][k] *= r;
            inv[col][k] *= r;
        }
        for row in 0..d {
            if row != col {
                let f = m[row][col];
                for k in 0..d {
                    m[row][k] -= f * m[col][k];
                    inv[row][k] -= f * inv[col][k];
                }
            }
        }
    }
    Some(inv)
}

impl Model {
    /// The force guards' rate bounds over the box `lo ≤ (q, q̇) ≤ hi` for paths with
    /// `|(q, q̇)'| ≤ rate` (components 0–3 the angles, 4–7 their rates), under constant
    /// torques `u` and the knee `locks` (see the module documentation). Only the stop
    /// torques of the knees in `stops` are bounded (the others are left infinite: a
    /// mode without their unlock guard does not need them).
    pub(crate) fn force_rate_bounds(
        &self,
        lo: &[f64; 8],
        hi: &[f64; 8],
        rate: &[f64; 8],
        u: &JointTorques,
        (locks, stops): (Locks, Locks),
    ) -> ForceRates {
        if !(lo.iter().chain(hi).chain(rate).all(|x| x.is_finite())) {
            return ForceRates::NONE;
        }
        let q: V4 = std::array::from_fn(|i| Iv::hull(lo[i], hi[i]));
        let v: V4 = std::array::from_fn(|i| Iv::hull(lo[4 + i], hi[4 + i]));
        let t = BoxTrig::new(&q);
        let m = self.box_mass_matrix(&t);
        let (map, d) = locks.reduction();
        let Some(p) = projector(&m, &map, d) else {
            return ForceRates::NONE;
        };
        let w: V4 = v.map(Iv::sqr);
        let f = self.box_forces(&t, &w, u);
        // P's rows (and columns) of coordinates sharing a reduced coordinate are the same
        // entries, so their products are the same bits: computed once.
        let first = |i: usize| (0..i).find(|&k| map[k] == map[i]);
        let mut a = [ZERO; 4];
        for i in 0..4 {
            a[i] = match first(i) {
                Some(k) => a[k],
                None => dot(&p[i], &f),
            };
        }
        // Each force's partial by a coordinate x is a row times z = ∂f/∂x − (∂M/∂x) q̈
        // (∂q̈/∂x = P z), plus the normal force's explicit part: the rows are
        // ρ = (b ∘ sin φ)ᵀ P for the normal force and σ_r = M_r P − e_r for the stop
        // torque of row r (the residual M_r q̈ − f_r differentiates to σ_r·z).
        let need = [
            true,
            stops.stance && locks.stance,
            stops.swing && locks.swing,
        ];
        let mut rows = [[ZERO; 4]; 3];
        for k in 0..4 {
            if let Some(k0) = first(k) {
                for row in &mut rows {
                    row[k] = row[k0];
                }
                continue;
            }
            for i in 0..4 {
                rows[0][k] = rows[0][k].add(t.s[i].mul(p[i][k]).scale(self.b[i]));
            }
            for r in [1, 2].into_iter().filter(|&r| need[r]) {
                for i in 0..4 {
                    rows[r][k] = rows[r][k].add(m[r][i].mul(p[i][k]));
                }
            }
        }
        for r in [1, 2] {
            rows[r][r] = rows[r][r].sub(Iv::point(1.0));
        }
        let mut bound = [0.0f64; 3];
        for j in 0..4 {
            let z_q = sub4(&self.box_df_dq(&t, &w, j), &self.box_dm_dq_a(&t, &a, j));
            let z_v = self.box_df_dv(&t, &v, j);
            // λ's own dependence: b_j (cos φ_j q̈_j − sin φ_j φ̇_j²) by q_j, 2 b_j cos φ_j φ̇_j
            // by q̇_j.
            let own_q = t.c[j].mul(a[j]).sub(t.s[j].mul(w[j])).scale(self.b[j]);
            let own_v = t.c[j].mul(v[j]).scale(2.0 * self.b[j]);
            for (k, row) in rows.iter().enumerate().filter(|(k, _)| need[*k]) {
                let (mut by_q, mut by_v) = (dot(row, &z_q), dot(row, &z_v));
                if k == 0 {
                    by_q = by_q.add(own_q);
                    by_v = by_v.add(own_v);
                }
                bound[k] += by_q.mag() * rate[j] + by_v.mag() * rate[4 + j];
            }
        }
        let widen = |x: f64| {
            if x.is_finite() {
                x * (1.0 + 1e-9)
            } else {
                f64::INFINITY
            }
        };
        ForceRates {
            normal_force: widen(bound[0]),
            stance_stop_torque: match (locks.stance, stops.stance) {
                (false, _) => 0.0,
                (true, true) => widen(bound[1]),
                (true, false) => f64::INFINITY,
            },
            swing_stop_torque: match (locks.swing, stops.swing) {
                (false, _) => 0.0,
                (true, true) => widen(bound[2]),
                (true, false) => f64::INFINITY,
            },
        }
    }

    /// M(q) over the box (as [`Model::mass_matrix`]).
    fn box_mass_matrix(&self, t: &BoxTrig) -> M4 {
        let r = self.radius;
        let mut m = [[ZERO; 4]; 4];
        for i in 0..4 {
            m[i][i] = Iv::point(self.a[i][i] + self.inertia[i]);
            for k in (i + 1)..4 {
                m[i][k] = t.cd[i][k].scale(self.a[i][k]);
                m[k][i] = m[i][k];
            }
        }
        let m00 = Iv::point(self.total_mass * r * r).add(ZERO);
        m[0][0] = m[0][0].add(m00).sub(t.c[0].scale(2.0 * r * self.b[0]));
        for k in 1..4 {
            let roll = t.c[k].scale(-r * self.b[k]);
            m[0][k] = m[0][k].add(roll);
            m[k][0] = m[k][0].add(roll);
        }
        m
    }

    /// (∂M/∂q_j)·q̈ over the box: ∂M/∂q_j has row and column j only (the terms
    /// −a_jk sin(φ_j − φ_k) off the diagonal; the rolling terms 2R b₀ sin φ₀ at (0, 0),
    /// R b_j sin φ_j at (0, j) and (j, 0)).
    fn box_dm_dq_a(&self, t: &BoxTrig, a: &V4, j: usize) -> V4 {
        let r = self.radius;
        let mut dm = [[ZERO; 4]; 4];
        for k in 0..4 {
            if k != j {
                // The mass matrix reads a above the diagonal.
                let x = t.sd[j][k].scale(-self.a[j.min(k)][j.max(k)]);
                dm[j][k] = x;
                dm[k][j] = x;
            }
        }
        if j == 0 {
            dm[0][0] = t.s[0].scale(2.0 * r * self.b[0]);
        } else {
            let roll = t.s[j].scale(r * self.b[j]);
            dm[0][j] = dm[0][j].add(roll);
            dm[j][0] = dm[j][0].add(roll);
        }
        // Only row and column j are non-zero: (dM·q̈)_i = dM_ij q̈_j for i ≠ j, and
        // row j in full.
        let mut out = [ZERO; 4];
        for i in 0..4 {
            out[i] = if i == j {
                dot(&dm[j], a)
            } else {
                dm[i][j].mul(a[j])
            };
        }
        out
    }

    /// f = Q(u) − h − G over the box (as [`Model::bias`], [`Model::gravity_terms`]);
    /// `w` = φ̇².
    fn box_forces(&self, t: &BoxTrig, w: &V4, u: &JointTorques) -> V4 {
        let qu = u.generalized();
        let g = self.gravity;
        let mut f = [ZERO; 4];
        for i in 0..4 {
            let mut h = ZERO;
            for k in 0..4 {
                if k != i {
                    h = h.add(t.sd[i][k].mul(w[k]).scale(self.a[i][k]));
                }
            }
            if i == 0 {
                for k in 0..4 {
                    h = h.add(t.s[k].mul(w[k]).scale(self.radius * self.b[k]));
                }
            }
            let mut grav = t.s[i]
                .scale(self.cos_slope)
                .sub(t.c[i].scale(self.sin_slope))
                .scale(g * self.b[i]);
            if i == 0 {
                grav = grav.add(Iv::point(
                    g * self.total_mass * self.radius * self.sin_slope,
                ));
            }
            f[i] = Iv::point(qu[i]).sub(h).sub(grav);
        }
        f
    }

    /// ∂f/∂q_j over the box (u constant).
    fn box_df_dq(&self, t: &BoxTrig, w: &V4, j: usize) -> V4 {
        let mut df = [ZERO; 4];
        for i in 0..4 {
            // ∂h_i/∂q_j: Σ_{k≠i} a_ik cos(φ_i − φ_k) φ̇_k² (δ_ij − δ_kj), and row 0's
            // rolling term R b_j cos φ_j φ̇_j².
            let mut dh = ZERO;
            if i == j {
                for k in 0..4 {
                    if k != i {
                        dh = dh.add(t.cd[i][k].mul(w[k]).scale(self.a[i][k]));
                    }
                }
            } else {
                dh = dh.sub(t.cd[i][j].mul(w[j]).scale(self.a[i][j]));
            }
            if i == 0 {
                dh = dh.add(t.c[j].mul(w[j]).scale(self.radius * self.b[j]));
            }
            let mut dg = ZERO;
            if i == j {
                dg = t.c[i]
                    .scale(self.cos_slope)
                    .add(t.s[i].scale(self.sin_slope))
                    .scale(self.gravity * self.b[i]);
            }
            df[i] = ZERO.sub(dh).sub(dg);
        }
        df
    }

    /// ∂f/∂q̇_j over the box: −∂h/∂q̇_j.
    fn box_df_dv(&self, t: &BoxTrig, v: &V4, j: usize) -> V4 {
        let mut df = [ZERO; 4];
        for i in 0..4 {
            let mut dh = ZERO;
            if i != j {
                dh = t.sd[i][j].mul(v[j]).scale(2.0 * self.a[i][j]);
            }
            if i == 0 {
                dh = dh.add(t.s[j].mul(v[j]).scale(2.0 * self.radius * self.b[j]));
            }
            df[i] = ZERO.sub(dh);
        }
        df
    }
}

#[cfg(test)]
mod tests {
    use crate::dynamics::{JointTorques, Locks};
    use crate::interval::{Iv, taylor_sin_cos};
    use crate::params::{ModelParams, Variant};
    use proptest::prelude::*;

    fn four(r: std::ops::Range<f64>) -> impl Strategy<Value = [f64; 4]> {
        proptest::array::uniform4(r)
    }

    /// The three forces at (q, q̇).
    fn forces(
        model: &crate::model::Model,
        y: &[f64; 8],
        u: &JointTorques,
        locks: Locks,
    ) -> [f64; 3] {
        let (q, qd) = ([y[0], y[1], y[2], y[3]], [y[4], y[5], y[6], y[7]]);
        let a = model.accelerations(&q, &qd, u, locks).unwrap();
        [a.normal_force, a.stance_stop_torque, a.swing_stop_torque]
    }

    proptest! {
        /// Along straight paths in (φ, φ̇) (q and q̇ moving independently, as on an
        /// interpolant) the forces change no faster than their bounds (difference
        /// quotients over 400 pieces), every lock pattern, random constant torques.
        #[test]
        fn force_rates_hold_along_paths(
            q0 in four(-0.8..0.8), v in four(-4.0..4.0),
            qd0 in four(-4.0..4.0), acc in four(-60.0..60.0),
            h in 1e-3f64..0.06, u in four(-3.0..3.0),
            stance in any::<bool>(), swing in any::<bool>(),
        ) {
            let model = ModelParams::default().check(Variant::KneeFree).unwrap();
            let u = JointTorques { hip: u[0], stance_knee: u[1], swing_knee: u[2] };
            let locks = Locks { stance, swing };
            let y_at = |s: f64| -> [f64; 8] {
                std::array::from_fn(|k| if k < 4 { q0[k] + v[k] * s } else { qd0[k - 4] + acc[k - 4] * s })
            };
            let (ya, yb) = (y_at(0.0), y_at(h));
            let lo: [f64; 8] = std::array::from_fn(|k| ya[k].min(yb[k]));
            let hi: [f64; 8] = std::array::from_fn(|k| ya[k].max(yb[k]));
            let rate: [f64; 8] = std::array::from_fn(|k| if k < 4 { v[k].abs() } else { acc[k - 4].abs() });
            let b = model.force_rate_bounds(&lo, &hi, &rate, &u, (locks, Locks::BOTH));
            let bound = [b.normal_force, b.stance_stop_torque, b.swing_stop_torque];
            let n = 400;
            let ds = h / f64::from(n);
            let mut prev = forces(&model, &ya, &u, locks);
            for k in 1..=n {
                let g = forces(&model, &y_at(h * f64::from(k) / f64::from(n)), &u, locks);
                for i in 0..3 {
                    let slope = (g[i] - prev[i]).abs() / ds;
                    prop_assert!(
                        slope <= bound[i] * (1.0 + 1e-9) + 1e-9,
                        "force {i}: slope {slope} > bound {}", bound[i]
                    );
                }
                prev = g;
            }
        }
    }

    proptest! {
        /// The sines and cosines of equal angles are shared (a locked knee's thigh and
        /// shank), the point's (`Trig::new`) and the box's (`BoxTrig::new`): every entry
        /// has the bits of its own computation.
        #[test]
        fn shared_sines_have_the_bits_of_their_own(
            q in four(-0.8..0.8), r in four(0.0..0.05), pattern in 0usize..8,
        ) {
            let (mut q, mut r) = (q, r);
            if pattern & 1 == 1 {
                (q[1], r[1]) = (q[0], r[0]);
            }
            if pattern & 2 == 2 {
                (q[3], r[3]) = (q[2], r[2]);
            }
            if pattern & 4 == 4 {
                // The same midpoint, another radius.
                (q[2], r[2]) = (q[0], 0.5 * r[0]);
            }
            let t = crate::dynamics::Trig::new(&q);
            let iv: [Iv; 4] = std::array::from_fn(|i| Iv::hull(q[i] - r[i], q[i] + r[i]));
            let b = super::BoxTrig::new(&iv);
            for i in 0..4 {
                let (s, c) = libm::sincos(q[i]);
                prop_assert_eq!((t.s[i].to_bits(), t.c[i].to_bits()), (s.to_bits(), c.to_bits()));
                let (s, c) = libm::sincos(iv[i].mid());
                let (bs, bc) = taylor_sin_cos(s, c, iv[i].rad(), 1.2e-16);
                let mut pairs = vec![(b.s[i], bs), (b.c[i], bc)];
                for k in (i + 1)..4 {
                    let ((si, ci), (sk, ck)) = (libm::sincos(iv[i].mid()), libm::sincos(iv[k].mid()));
                    let r = (iv[i].rad() + iv[k].rad()) * (1.0 + 4.0 * f64::EPSILON);
                    let (ds, dc) = taylor_sin_cos(si * ck - ci * sk, ci * ck + si * sk, r, 1.2e-15);
                    pairs.extend([(b.sd[i][k], ds), (b.sd[k][i], ds.scale(-1.0)), (b.cd[i][k], dc), (b.cd[k][i], dc)]);
                }
                for (x, y) in pairs {
                    prop_assert_eq!(
                        (x.mid().to_bits(), x.rad().to_bits()),
                        (y.mid().to_bits(), y.rad().to_bits())
                    );
                }
            }
        }
    }

    /// Only bitwise equal angles share: +0 and −0 compare equal but their sines differ
    /// in sign.
    #[test]
    fn signed_zeros_do_not_share() {
        let t = crate::dynamics::Trig::new(&[0.0, -0.0, 0.3, 0.3]);
        assert_eq!(t.s[0].to_bits(), 0.0f64.to_bits());
        assert_eq!(t.s[1].to_bits(), (-0.0f64).to_bits());
        assert_eq!(t.s[3].to_bits(), libm::sincos(0.3).0.to_bits());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(96))]
        /// At a point box the enclosures are tight, so the bound for a path moving
        /// coordinate j alone at unit rate is |∂F/∂x_j| itself: every partial of the
        /// three forces (interval mass matrix, its derivatives, the forces and theirs,
        /// the projector) against central differences of `Model::accelerations`, every
        /// lock pattern, random torques. A wrong term in any of them changes a partial.
        #[test]
        fn a_point_box_gives_the_forces_partials(
            q in four(-0.8..0.8), qd in four(-4.0..4.0), u in four(-3.0..3.0),
            stance in any::<bool>(), swing in any::<bool>(),
        ) {
            let model = ModelParams::default().check(Variant::KneeFree).unwrap();
            let u = JointTorques { hip: u[0], stance_knee: u[1], swing_knee: u[2] };
            let locks = Locks { stance, swing };
            let y: [f64; 8] = std::array::from_fn(|k| if k < 4 { q[k] } else { qd[k - 4] });
            for j in 0..8 {
                let mut rate = [0.0; 8];
                rate[j] = 1.0;
                let b = model.force_rate_bounds(&y, &y, &rate, &u, (locks, Locks::BOTH));
                let bound = [b.normal_force, b.stance_stop_torque, b.swing_stop_torque];
                let h = 1e-6;
                let (mut up, mut down) = (y, y);
                up[j] += h;
                down[j] -= h;
                let (fu, fd) = (forces(&model, &up, &u, locks), forces(&model, &down, &u, locks));
                let held = [true, locks.stance, locks.swing];
                for i in 0..3 {
                    if !held[i] {
                        prop_assert_eq!(bound[i], 0.0);
                        continue;
                    }
                    let partial = ((fu[i] - fd[i]) / (2.0 * h)).abs();
                    prop_assert!(
                        (bound[i] - partial).abs() <= 1e-5 * partial.max(1.0),
                        "force {i}, coordinate {j}: bound {} against |∂F/∂x| {partial}", bound[i]
                    );
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        /// The projector's enclosure over wide boxes (up to ±0.6 rad, where the
        /// second-order tail E²(I − E)⁻¹C of the inverse matters): the reduced inverse
        /// at every corner of the box and at random points of it lies in the enclosure
        /// (within the float inverse's own rounding), every lock pattern. Boxes too
        /// wide for an enclosure (‖E‖∞ ≥ 1/2) are skipped, as the bound skips them.
        #[test]
        fn the_projector_encloses_every_inverse_of_wide_boxes(
            q in four(-0.8..0.8), r in four(0.0..0.6),
            stance in any::<bool>(), swing in any::<bool>(),
            picks in proptest::collection::vec(four(0.0..1.0), 16),
        ) {
            let model = ModelParams::default().check(Variant::KneeFree).unwrap();
            let iv: [Iv; 4] = std::array::from_fn(|i| Iv::hull(q[i] - r[i], q[i] + r[i]));
            let m = model.box_mass_matrix(&super::BoxTrig::new(&iv));
            let (map, d) = Locks { stance, swing }.reduction();
            let Some(p) = super::projector(&m, &map, d) else {
                return Ok(());
            };
            let corners = (0..16).map(|c: usize| std::array::from_fn(|i| f64::from(u8::from((c >> i) & 1 == 1))));
            for f in corners.chain(picks) {
                let at: [f64; 4] = std::array::from_fn(|i| q[i] - r[i] + 2.0 * r[i] * f[i]);
                let mp = model.mass_matrix(&at);
                let mut mr = [[0.0; 4]; 4];
                for i in 0..4 {
                    for k in 0..4 {
                        mr[map[i]][map[k]] += mp[i][k];
                    }
                }
                let inv = super::invert(&mr, d).unwrap();
                for i in 0..4 {
                    for k in 0..4 {
                        let (x, e) = (inv[map[i]][map[k]], p[i][k]);
                        prop_assert!(
                            (x - e.mid()).abs() <= e.rad() + 1e-12 * x.abs().max(1.0),
                            "P[{i}][{k}] = {x} at {at:?} outside {e:?}"
                        );
                    }
                }
            }
        }
    }

    /// The series' tail bound is the documented one, margins included: ‖C‖∞·e²/(1 − e)
    /// with e = ‖E‖∞·(1 + 1e-12), times 1 + 1e-12; no bound from e ≥ 1/2, a NaN or an
    /// infinite ‖C‖∞.
    #[test]
    fn the_series_tail_is_its_documented_bound() {
        for (e_sum, norm_c) in [(0.25, 2.0), (0.1, 37.5), (0.49, 1.0), (1e-9, 3.0)] {
            let e = e_sum * (1.0 + 1e-12);
            let want = norm_c * e * e / (1.0 - e) * (1.0 + 1e-12);
            let got = super::series_tail(e_sum, norm_c).unwrap();
            assert!(
                (got - want).abs() <= 1e-15 * want,
                "{e_sum}, {norm_c}: {got} against {want}"
            );
            // Above the exact tail by the two margins, no more.
            let exact = norm_c * e_sum * e_sum / (1.0 - e_sum);
            assert!(got > exact * (1.0 + 2e-12) && got < exact * (1.0 + 1e-11));
        }
        for (e_sum, norm_c) in [
            (0.5, 1.0),
            (0.7, 1.0),
            (f64::NAN, 1.0),
            (0.1, f64::INFINITY),
        ] {
            assert_eq!(super::series_tail(e_sum, norm_c), None, "{e_sum}, {norm_c}");
        }
    }

    /// The bound is not vacuous: on a stance-like state and a 10 ms box it is finite
    /// and within a modest factor of the largest difference quotient.
    #[test]
    fn a_short_box_gives_a_finite_bound() {
        let model = ModelParams::default().check(Variant::KneeFree).unwrap();
        let (q0, v) = ([0.2, 0.2, -0.2, -0.3], [-1.0, -1.0, 1.5, 1.0]);
        let (qd0, acc) = ([-1.0, -1.0, 1.5, 1.0], [2.0, 2.0, -5.0, -3.0]);
        let u = JointTorques::ZERO;
        let h = 0.01;
        let y_at = |s: f64| -> [f64; 8] {
            std::array::from_fn(|k| {
                if k < 4 {
                    q0[k] + v[k] * s
                } else {
                    qd0[k - 4] + acc[k - 4] * s
                }
            })
        };
        let (ya, yb) = (y_at(0.0), y_at(h));
        let lo: [f64; 8] = std::array::from_fn(|k| ya[k].min(yb[k]));
        let hi: [f64; 8] = std::array::from_fn(|k| ya[k].max(yb[k]));
        let rate: [f64; 8] =
            std::array::from_fn(|k| if k < 4 { v[k].abs() } else { acc[k - 4].abs() });
        let b = model.force_rate_bounds(&lo, &hi, &rate, &u, (Locks::BOTH, Locks::BOTH));
        let (fa, fb) = (
            forces(&model, &ya, &u, Locks::BOTH),
            forces(&model, &yb, &u, Locks::BOTH),
        );
        let slope = (fb[0] - fa[0]).abs() / h;
        eprintln!(
            "normal force: bound {} against chord slope {slope}",
            b.normal_force
        );
        assert!(b.normal_force.is_finite() && b.normal_force >= slope);
        assert!(
            b.normal_force < 100.0 * slope.max(1.0),
            "{}",
            b.normal_force
        );
    }
}
