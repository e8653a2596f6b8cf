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
use crate::interval::Iv;
use crate::model::Model;

type V4 = [Iv; 4];
type M4 = [[Iv; 4]; 4];

const ZERO: Iv = Iv { lo: 0.0, hi: 0.0 };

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
        for i in 0..4 {
            (t.s[i], t.c[i]) = q[i].sin_cos();
            for k in (i + 1)..4 {
                let (s, c) = q[i].sub(q[k]).sin_cos();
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

fn mat_vec(m: &M4, v: &V4) -> V4 {
    [dot(&m[0], v), dot(&m[1], v), dot(&m[2], v), dot(&m[3], v)]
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
/// the box too wide (`‖I − C·Mᵣ‖∞ ≥ 1/2`).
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
            mid[i][k] = 0.5 * mr[i][k].lo + 0.5 * mr[i][k].hi;
        }
    }
    let c = invert(&mid, d)?;
    let (mut e, mut norm_c) = (0.0f64, 0.0f64);
    for i in 0..d {
        let (mut row_e, mut row_c) = (0.0, 0.0);
        for j in 0..d {
            let mut x = Iv::point(if i == j { 1.0 } else { 0.0 });
            for k in 0..d {
                x = x.sub(mr[k][j].scale(c[i][k]));
            }
            row_e += x.mag();
            row_c += c[i][j].abs();
        }
        e = e.max(row_e);
        norm_c = norm_c.max(row_c);
    }
    // The sums above add magnitudes; a relative 1e-12 covers their rounding.
    let e = e * (1.0 + 1e-12);
    if !(e < 0.5) || !norm_c.is_finite() {
        return None;
    }
    let delta = norm_c * (1.0 + 1e-12) * e / (1.0 - e) * (1.0 + 1e-12);
    let mut p = [[ZERO; 4]; 4];
    for i in 0..4 {
        for k in 0..4 {
            let x = c[map[i]][map[k]];
            p[i][k] = Iv::hull(x - delta, x + delta).add(ZERO);
        }
    }
    Some(p)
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
    /// torques `u` and the knee `locks` (see the module documentation).
    pub(crate) fn force_rate_bounds(
        &self,
        lo: &[f64; 8],
        hi: &[f64; 8],
        rate: &[f64; 8],
        u: &JointTorques,
        locks: Locks,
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
        let a = mat_vec(&p, &f);
        // Partials of q̈ and of the three forces by each q_j and q̇_j.
        let no_dm = [[ZERO; 4]; 4];
        let mut bound = [0.0f64; 3];
        for j in 0..4 {
            let (dm, df) = (self.box_dm_dq(&t, j), self.box_df_dq(&t, &w, j));
            let da = mat_vec(&p, &sub4(&df, &mat_vec(&dm, &a)));
            // λ's own dependence: b_j (cos φ_j q̈_j − sin φ_j φ̇_j²) by q_j, 2 b_j cos φ_j φ̇_j
            // by q̇_j.
            let own_q = t.c[j].mul(a[j]).sub(t.s[j].mul(w[j])).scale(self.b[j]);
            let by_q = self.force_partials(&t, &m, &a, (&dm, &df, &da), own_q);
            let dfv = self.box_df_dv(&t, &v, j);
            let dav = mat_vec(&p, &dfv);
            let own_v = t.c[j].mul(v[j]).scale(2.0 * self.b[j]);
            let by_v = self.force_partials(&t, &m, &a, (&no_dm, &dfv, &dav), own_v);
            for k in 0..3 {
                bound[k] += by_q[k].mag() * rate[j] + by_v[k].mag() * rate[4 + j];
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
            stance_stop_torque: if locks.stance { widen(bound[1]) } else { 0.0 },
            swing_stop_torque: if locks.swing { widen(bound[2]) } else { 0.0 },
        }
    }

    /// The partials of (normal force, stance stop torque, swing stop torque) by one
    /// coordinate x, from ∂M/∂x, ∂f/∂x, ∂q̈/∂x and the normal force's explicit part.
    fn force_partials(
        &self,
        t: &BoxTrig,
        m: &M4,
        a: &V4,
        (dm, df, da): (&M4, &V4, &V4),
        own_normal: Iv,
    ) -> [Iv; 3] {
        let mut normal = own_normal;
        for i in 0..4 {
            normal = normal.add(t.s[i].mul(da[i]).scale(self.b[i]));
        }
        let stop = |r: usize| dot(&dm[r], a).add(dot(&m[r], da)).sub(df[r]);
        [normal, stop(1), stop(2)]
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

    /// ∂M/∂q_j over the box.
    fn box_dm_dq(&self, t: &BoxTrig, j: usize) -> M4 {
        let r = self.radius;
        let mut dm = [[ZERO; 4]; 4];
        for k in 0..4 {
            if k != j {
                // d/dq_j [a_jk cos(φ_j − φ_k)] = −a_jk sin(φ_j − φ_k) (the mass matrix
                // reads a above the diagonal).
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
        dm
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
