//! Equations of motion (documented in the crate docs, section "Equations of motion").

use crate::model::Model;

/// The closed form of the compass walker (both knees locked), which the solves below
/// dispatch to.
mod compass;

/// Which knees are held rigid at a stop during a dynamics evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Locks {
    /// Stance knee rigid.
    pub stance: bool,
    /// Swing knee rigid.
    pub swing: bool,
}

impl Locks {
    /// No knee locked (4 DOF).
    pub const NONE: Locks = Locks {
        stance: false,
        swing: false,
    };
    /// Both knees locked (2 DOF, the compass walker).
    pub const BOTH: Locks = Locks {
        stance: true,
        swing: true,
    };

    /// Maps each full coordinate to its reduced coordinate (a locked knee makes its
    /// thigh and shank one coordinate). Returns (map, number of reduced coordinates).
    pub(crate) fn reduction(self) -> ([usize; 4], usize) {
        match (self.stance, self.swing) {
            (false, false) => ([0, 1, 2, 3], 4),
            (true, false) => ([0, 0, 1, 2], 3),
            (false, true) => ([0, 1, 2, 2], 3),
            (true, true) => ([0, 0, 1, 1], 2),
        }
    }
}

/// Joint torques \[N·m\], defined by the work they do (model §3).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct JointTorques {
    /// Hip torque u_h (work u_h·ḣ, ḣ = φ̇_swing thigh − φ̇_stance thigh).
    pub hip: f64,
    /// Stance knee torque (work u·κ̇_stance; positive flexes).
    pub stance_knee: f64,
    /// Swing knee torque (work u·κ̇_swing; positive flexes).
    pub swing_knee: f64,
}

impl JointTorques {
    /// Zero torques.
    pub const ZERO: JointTorques = JointTorques {
        hip: 0.0,
        stance_knee: 0.0,
        swing_knee: 0.0,
    };

    /// Component-wise sum.
    pub fn plus(self, o: JointTorques) -> JointTorques {
        JointTorques {
            hip: self.hip + o.hip,
            stance_knee: self.stance_knee + o.stance_knee,
            swing_knee: self.swing_knee + o.swing_knee,
        }
    }

    /// Generalized forces Q = Σ u_j ∂(joint angle j)/∂q, by virtual work.
    pub fn generalized(self) -> [f64; 4] {
        [
            -self.stance_knee,
            self.stance_knee - self.hip,
            self.hip + self.swing_knee,
            -self.swing_knee,
        ]
    }

    /// Instantaneous power Σ u_j·(joint rate j) and its absolute version Σ |u_j·rate_j|.
    pub fn power(self, qd: &[f64; 4]) -> (f64, f64) {
        let rates = joint_rates(qd);
        let p = [
            self.hip * rates[0],
            self.stance_knee * rates[1],
            self.swing_knee * rates[2],
        ];
        (p[0] + p[1] + p[2], p[0].abs() + p[1].abs() + p[2].abs())
    }
}

/// Joint rates (ḣ, κ̇_stance, κ̇_swing) from segment rates.
pub fn joint_rates(qd: &[f64; 4]) -> [f64; 3] {
    [qd[2] - qd[1], qd[1] - qd[0], qd[2] - qd[3]]
}

/// Result of one dynamics evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Accelerations {
    /// Link angular accelerations q̈ [rad/s²].
    pub qdd: [f64; 4],
    /// Torque the stance knee's stop supplies \[N·m\] (positive pushes towards flexion);
    /// 0 when that knee is free.
    pub stance_stop_torque: f64,
    /// Torque the swing knee's stop supplies \[N·m\]; 0 when that knee is free.
    pub swing_stop_torque: f64,
    /// Ground force on the stance foot normal to the slope \[N\] (positive pushes up).
    pub normal_force: f64,
    /// Ground force on the stance foot along the slope \[N\].
    pub tangential_force: f64,
}

/// Sines and cosines of the four segment angles, computed once per evaluation.
///
/// With `libm::sincos` (the Rust port of musl's, i.e. FreeBSD's fdlibm kernels, error
/// < 1 ulp) rather than the platform's `f64::sin_cos`: the sines and cosines were a
/// quarter of an episode's instructions, and the four angles cost 19 ns against 29 ns
/// with glibc (`cargo bench --bench dynamics -- trig`); fdlibm is also the same code on
/// every platform, so results do not depend on the C library.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Trig {
    pub(crate) s: [f64; 4],
    pub(crate) c: [f64; 4],
}

impl Trig {
    pub(crate) fn new(q: &[f64; 4]) -> Trig {
        let mut s = [0.0; 4];
        let mut c = [0.0; 4];
        for i in 0..4 {
            // A locked knee keeps its thigh and shank at the same angle, bit for bit (the
            // reduced solve gives them the same acceleration): reuse the sine and cosine
            // of an equal angle (the same bits: libm::sincos is a function of its input).
            let (si, ci) = match (0..i).find(|&k| q[k].to_bits() == q[i].to_bits()) {
                Some(k) => (s[k], c[k]),
                None => libm::sincos(q[i]),
            };
            s[i] = si;
            c[i] = ci;
        }
        Trig { s, c }
    }
}

impl Model {
    /// The 4×4 mass matrix M(q) of the rolling chain (all knees free).
    ///
    /// M_{ik} = A_{ik} cos(φᵢ − φ_k) + Iᵢ δ_{ik} + rolling terms on row/column 0:
    /// + m R² at (0,0) and − R (b_k cos φ_k) on row 0 / column 0 (docs/model.md §3).
    pub fn mass_matrix(&self, q: &[f64; 4]) -> [[f64; 4]; 4] {
        self.mass_matrix_trig(&Trig::new(q))
    }

    pub(crate) fn mass_matrix_trig(&self, t: &Trig) -> [[f64; 4]; 4] {
        let r = self.radius;
        let mut m = [[0.0; 4]; 4];
        for i in 0..4 {
            m[i][i] = self.a[i][i] + self.inertia[i];
            for k in (i + 1)..4 {
                let cik = t.c[i] * t.c[k] + t.s[i] * t.s[k];
                m[i][k] = self.a[i][k] * cik;
                m[k][i] = m[i][k];
            }
        }
        m[0][0] += self.total_mass * r * r - 2.0 * r * self.b[0] * t.c[0];
        for k in 1..4 {
            let roll = -r * self.b[k] * t.c[k];
            m[0][k] += roll;
            m[k][0] += roll;
        }
        m
    }

    /// Coriolis and centrifugal terms h(q, q̇) = Ṁq̇ − ½ ∂(q̇ᵀMq̇)/∂q:
    /// hᵢ = Σ_k A_{ik} sin(φᵢ − φ_k) φ̇_k² + δ_{i0} R Σ_k b_k sin φ_k φ̇_k².
    pub fn bias(&self, q: &[f64; 4], qd: &[f64; 4]) -> [f64; 4] {
        self.bias_trig(&Trig::new(q), qd)
    }

    pub(crate) fn bias_trig(&self, t: &Trig, qd: &[f64; 4]) -> [f64; 4] {
        let w2 = [qd[0] * qd[0], qd[1] * qd[1], qd[2] * qd[2], qd[3] * qd[3]];
        let mut h = [0.0; 4];
        for i in 0..4 {
            for k in 0..4 {
                if k != i {
                    let sik = t.s[i] * t.c[k] - t.c[i] * t.s[k];
                    h[i] += self.a[i][k] * sik * w2[k];
                }
            }
        }
        let mut roll = 0.0;
        for k in 0..4 {
            roll += self.b[k] * t.s[k] * w2[k];
        }
        h[0] += self.radius * roll;
        h
    }

    /// Gravity terms G(q) = ∂V/∂q: Gᵢ = g bᵢ sin(φᵢ − ε) + δ_{i0} g m R sin ε.
    pub fn gravity_terms(&self, q: &[f64; 4]) -> [f64; 4] {
        self.gravity_trig(&Trig::new(q))
    }

    pub(crate) fn gravity_trig(&self, t: &Trig) -> [f64; 4] {
        let g = self.gravity;
        let mut out = [0.0; 4];
        for i in 0..4 {
            out[i] = g * self.b[i] * (t.s[i] * self.cos_slope - t.c[i] * self.sin_slope);
        }
        out[0] += g * self.total_mass * self.radius * self.sin_slope;
        out
    }

    /// Solves the equations of motion at (q, q̇) with joint torques `u` and the knees
    /// in `locks` held rigid. Returns `None` if the reduced mass matrix is singular.
    pub fn accelerations(
        &self,
        q: &[f64; 4],
        qd: &[f64; 4],
        u: &JointTorques,
        locks: Locks,
    ) -> Option<Accelerations> {
        self.accelerations_trig(&Trig::new(q), qd, u, locks)
    }

    /// [`Model::accelerations`] from precomputed sines and cosines of q.
    pub(crate) fn accelerations_trig(
        &self,
        t: &Trig,
        qd: &[f64; 4],
        u: &JointTorques,
        locks: Locks,
    ) -> Option<Accelerations> {
        if self.compass_path(locks) && compass::is_compass_state(t, qd) {
            return self.compass_accelerations(t, qd, u, true);
        }
        self.reduced_accelerations(t, qd, u, locks)
    }

    /// Whether the compass walker's closed form serves these locks: the knee-locked
    /// variant only (the knee-free walker, whose walks the learning studies sample, keeps
    /// the bits of the reduced solve also where both its knees are locked).
    #[inline]
    fn compass_path(&self, locks: Locks) -> bool {
        locks == Locks::BOTH && self.variant() == crate::params::Variant::KneeLocked
    }

    /// [`Model::accelerations_trig`] by the 4×4 matrices and the reduced solve, whatever
    /// the state (the compass walker's closed form is checked against it).
    pub(crate) fn reduced_accelerations(
        &self,
        t: &Trig,
        qd: &[f64; 4],
        u: &JointTorques,
        locks: Locks,
    ) -> Option<Accelerations> {
        let (m, f) = self.mass_and_forces(t, qd, u);
        let qdd = solve_reduced(&m, &f, locks)?;
        // Residual of the full equations = Aᵀλ = (−λ_st, λ_st, λ_sw, −λ_sw).
        let residual = |i: usize| -> f64 {
            let mut s = -f[i];
            for k in 0..4 {
                s += m[i][k] * qdd[k];
            }
            s
        };
        let stance_stop_torque = if locks.stance { residual(1) } else { 0.0 };
        let swing_stop_torque = if locks.swing { residual(2) } else { 0.0 };
        let (normal_force, tangential_force) = self.ground_force_trig(t, qd, &qdd);
        Some(Accelerations {
            qdd,
            stance_stop_torque,
            swing_stop_torque,
            normal_force,
            tangential_force,
        })
    }

    /// Link accelerations only (the integrator's right-hand side): no stop torques
    /// or ground force. `None` if the reduced mass matrix is singular.
    pub fn segment_accelerations(
        &self,
        q: &[f64; 4],
        qd: &[f64; 4],
        u: &JointTorques,
        locks: Locks,
    ) -> Option<[f64; 4]> {
        let t = Trig::new(q);
        if self.compass_path(locks) && compass::is_compass_state(&t, qd) {
            return self.compass_accelerations(&t, qd, u, false).map(|a| a.qdd);
        }
        let (m, f) = self.mass_and_forces(&t, qd, u);
        solve_reduced(&m, &f, locks)
    }

    /// M(q) and the right-hand side f = Q(u) − h − G of M q̈ = f (+ stop torques).
    #[inline]
    fn mass_and_forces(
        &self,
        t: &Trig,
        qd: &[f64; 4],
        u: &JointTorques,
    ) -> ([[f64; 4]; 4], [f64; 4]) {
        let m = self.mass_matrix_trig(t);
        let h = self.bias_trig(t, qd);
        let g = self.gravity_trig(t);
        let qu = u.generalized();
        let f = [
            qu[0] - h[0] - g[0],
            qu[1] - h[1] - g[1],
            qu[2] - h[2] - g[2],
            qu[3] - h[3] - g[3],
        ];
        (m, f)
    }

    /// Ground force on the stance foot from the linear momentum balance
    /// F = Σ m_j a_j − m g_vec, with a_j from the chain's accelerations.
    pub(crate) fn ground_force_trig(&self, t: &Trig, qd: &[f64; 4], qdd: &[f64; 4]) -> (f64, f64) {
        let mut ay = 0.0;
        let mut ax = -self.total_mass * self.radius * qdd[0];
        for i in 0..4 {
            let w2 = qd[i] * qd[i];
            ay += self.b[i] * (t.s[i] * qdd[i] + t.c[i] * w2);
            ax += self.b[i] * (t.c[i] * qdd[i] - t.s[i] * w2);
        }
        let mg = self.total_mass * self.gravity;
        (ay + mg * self.cos_slope, ax - mg * self.sin_slope)
    }

    /// Kinetic energy T = ½ q̇ᵀ M(q) q̇ \[J\] (rolling contact enforced).
    pub fn kinetic_energy(&self, q: &[f64; 4], qd: &[f64; 4]) -> f64 {
        let m = self.mass_matrix(q);
        let mut t = 0.0;
        for i in 0..4 {
            for k in 0..4 {
                t += qd[i] * m[i][k] * qd[k];
            }
        }
        0.5 * t
    }

    /// Potential energy V = −Σ m_j g_vec·p_j \[J\], with the stance foot's arc centre at
    /// global slope coordinate x = `centre_x`.
    pub fn potential_energy(&self, q: &[f64; 4], centre_x: f64) -> f64 {
        let t = Trig::new(q);
        let mut sx = self.total_mass * centre_x;
        let mut sy = self.total_mass * self.radius;
        for i in 0..4 {
            sx += self.b[i] * t.s[i];
            sy -= self.b[i] * t.c[i];
        }
        -self.gravity * (self.sin_slope * sx - self.cos_slope * sy)
    }
}

/// Cholesky solve of the reduced system (SᵀMS) q̈ᵣ = Sᵀf; returns q̈ = S q̈ᵣ.
fn solve_reduced(m: &[[f64; 4]; 4], f: &[f64; 4], locks: Locks) -> Option<[f64; 4]> {
    // One arm per lock pattern with its map as a constant, so that `reduce` unrolls
    // into plain additions (the same additions in the same order as the generic loop).
    match (locks.stance, locks.swing) {
        (false, false) => solve_spd::<4>(m, f),
        (true, false) => solve_mapped::<3>(m, f, &[0, 0, 1, 2]),
        (false, true) => solve_mapped::<3>(m, f, &[0, 1, 2, 2]),
        (true, true) => solve_mapped::<2>(m, f, &[0, 0, 1, 1]),
    }
}

/// The reduced solve for one reduction `map` with `D` reduced coordinates.
#[inline(always)]
fn solve_mapped<const D: usize>(
    m: &[[f64; 4]; 4],
    f: &[f64; 4],
    map: &[usize; 4],
) -> Option<[f64; 4]> {
    let (mr, fr) = reduce(m, f, map);
    let x = solve_spd::<D>(&mr, &fr)?;
    Some([x[map[0]], x[map[1]], x[map[2]], x[map[3]]])
}

/// Lower-triangular Cholesky factor of the leading D×D block and the reciprocals of its
/// diagonal (fully unrolled for the small fixed D); `None` if a pivot is not positive
/// relative to the largest diagonal entry.
#[inline(always)]
fn cholesky<const D: usize>(a: &[[f64; 4]; 4]) -> Option<([[f64; D]; D], [f64; D])> {
    let mut l = [[0.0; D]; D];
    let mut inv_diag = [0.0; D];
    let mut scale = 0.0f64;
    for i in 0..D {
        scale = scale.max(a[i][i].abs());
    }
    for i in 0..D {
        for k in 0..=i {
            let mut s = a[i][k];
            for j in 0..k {
                s -= l[i][j] * l[k][j];
            }
            if i == k {
                // Written negated on purpose: a NaN pivot must also be rejected.
                #[allow(clippy::neg_cmp_op_on_partial_ord)]
                if !(s > 1e-14 * scale) {
                    return None;
                }
                let d = s.sqrt();
                l[i][i] = d;
                inv_diag[i] = 1.0 / d;
            } else {
                l[i][k] = s * inv_diag[k];
            }
        }
    }
    Some((l, inv_diag))
}

/// Solves the leading D×D block of an SPD system by Cholesky.
#[inline(always)]
fn solve_spd<const D: usize>(a: &[[f64; 4]; 4], b: &[f64; 4]) -> Option<[f64; 4]> {
    let (l, inv_diag) = cholesky::<D>(a)?;
    let mut y = [0.0; D];
    for i in 0..D {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s * inv_diag[i];
    }
    let mut x = [0.0; 4];
    for i in (0..D).rev() {
        let mut s = y[i];
        for k in (i + 1)..D {
            s -= l[k][i] * x[k];
        }
        x[i] = s * inv_diag[i];
    }
    Some(x)
}

/// SᵀMS and Sᵀf for the reduction `map` (full coordinate → reduced coordinate).
#[inline(always)]
fn reduce(m: &[[f64; 4]; 4], f: &[f64; 4], map: &[usize; 4]) -> ([[f64; 4]; 4], [f64; 4]) {
    let mut mr = [[0.0; 4]; 4];
    let mut fr = [0.0; 4];
    for i in 0..4 {
        fr[map[i]] += f[i];
        for k in 0..4 {
            mr[map[i]][map[k]] += m[i][k];
        }
    }
    (mr, fr)
}

/// Smallest squared Cholesky pivot of the reduced mass matrix, relative to its largest
/// diagonal entry (0 when not positive definite).
pub(crate) fn reduced_min_pivot(m: &[[f64; 4]; 4], locks: Locks) -> f64 {
    let (map, n) = locks.reduction();
    let (mr, _) = reduce(m, &[0.0; 4], &map);
    let scale = (0..n).map(|i| mr[i][i].abs()).fold(0.0, f64::max);
    if scale <= 0.0 || !scale.is_finite() {
        return 0.0;
    }
    let diag = |inv: &[f64]| {
        inv.iter()
            .map(|d| 1.0 / (d * d * scale))
            .fold(f64::INFINITY, f64::min)
    };
    match n {
        4 => cholesky::<4>(&mr).map_or(0.0, |(_, inv)| diag(&inv)),
        3 => cholesky::<3>(&mr).map_or(0.0, |(_, inv)| diag(&inv)),
        _ => cholesky::<2>(&mr).map_or(0.0, |(_, inv)| diag(&inv)),
    }
}
