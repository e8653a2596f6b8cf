//! An independent reference implementation of the walker's mechanics, written from the
//! model specification (docs/model.md §2–§4, its rules, not its derivation) only: positions by walking the chain
//! segment by segment, velocities and accelerations by finite differences of those
//! positions, kinetic energy as ½Σm v² + ½ΣI ω², potential energy as −Σ m g·p, and every
//! Lagrangian term by numerical differentiation. Nothing here uses the crate's pose,
//! coefficient tables, mass matrix or energies.
//!
//! Configurations are *free*: z = (x_C, y_C, φ₁, φ₂, φ₃, φ₄), the stance foot's arc
//! centre C released from the ground. A rolling state has y_C = R and
//! x_C = x₀ − R φ₁ (rolling without slip of a circle of radius R whose body angle is
//! φ₁), so its free velocity is (−R φ̇₁, 0, φ̇).

use biped_dynamics::ModelParams;

/// A point of the plane.
pub type V2 = [f64; 2];
/// A free configuration or free velocity (x_C, y_C, φ₁..φ₄).
pub type Z = [f64; 6];

/// Indices of the named points returned by [`Reference::points`].
pub mod pt {
    pub const ST_CENTRE: usize = 0;
    pub const ST_ANKLE: usize = 1;
    pub const ST_SHANK: usize = 2;
    pub const ST_KNEE: usize = 3;
    pub const ST_THIGH: usize = 4;
    pub const HIP: usize = 5;
    pub const SW_THIGH: usize = 6;
    pub const SW_KNEE: usize = 7;
    pub const SW_SHANK: usize = 8;
    pub const SW_CENTRE: usize = 9;
    pub const SW_ANKLE: usize = 10;
    pub const COUNT: usize = 11;
}

/// Bit masks over the seven bodies (for momenta of sub-systems).
#[allow(dead_code)]
pub mod body {
    pub const ST_FOOT: u8 = 1 << 0;
    pub const ST_SHANK: u8 = 1 << 1;
    pub const ST_THIGH: u8 = 1 << 2;
    pub const HIP: u8 = 1 << 3;
    pub const SW_THIGH: u8 = 1 << 4;
    pub const SW_SHANK: u8 = 1 << 5;
    pub const SW_FOOT: u8 = 1 << 6;
    pub const ALL: u8 = 0x7f;
    /// The stance leg: thigh, shank and foot.
    pub const ST_LEG: u8 = ST_FOOT | ST_SHANK | ST_THIGH;
    /// The swing leg: thigh, shank and foot.
    pub const SW_LEG: u8 = SW_FOOT | SW_SHANK | SW_THIGH;
}

#[derive(Clone, Copy, Debug)]
struct Body {
    /// Index into the point array.
    point: usize,
    mass: f64,
    /// Inertia about the body's own centre of mass and the index of its angle in q.
    inertia: f64,
    angle: usize,
}

/// The independent model.
#[derive(Clone, Debug)]
pub struct Reference {
    pub p: ModelParams,
    bodies: [Body; 7],
}

/// Unit vector from the proximal to the distal end of a segment at absolute angle φ.
fn e(phi: f64) -> V2 {
    [phi.sin(), -phi.cos()]
}

fn add(a: V2, s: f64, b: V2) -> V2 {
    [a[0] + s * b[0], a[1] + s * b[1]]
}

pub fn cross(a: V2, b: V2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// First derivative at 0 by the 4th-order central stencil.
pub fn d1<const N: usize>(f: impl Fn(f64) -> [f64; N], h: f64) -> [f64; N] {
    let (a, b, c, d) = (f(2.0 * h), f(h), f(-h), f(-2.0 * h));
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = (-a[i] + 8.0 * b[i] - 8.0 * c[i] + d[i]) / (12.0 * h);
    }
    out
}

/// Second derivative at 0 by the 4th-order central stencil.
pub fn d2<const N: usize>(f: impl Fn(f64) -> [f64; N], h: f64) -> [f64; N] {
    let (a, b, z, c, d) = (f(2.0 * h), f(h), f(0.0), f(-h), f(-2.0 * h));
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = (-a[i] + 16.0 * b[i] - 30.0 * z[i] + 16.0 * c[i] - d[i]) / (12.0 * h * h);
    }
    out
}

/// Step of the finite differences in the configuration \[rad\] and in time \[s\]. With the
/// 4th-order stencils the truncation error is ~h⁴·|f⁽⁵⁾|/30 ≈ 1e-13 and the rounding
/// error ~ε·|f|/h ≈ 1e-13 (relative), so first derivatives are good to ~1e-12.
pub const H: f64 = 1e-3;

/// Step of second-derivative stencils: rounding ~ε|p|/h² ≈ 1e-11, truncation
/// ~h⁴|f⁽⁶⁾|/90 ≈ 5e-12 (per unit rate squared).
pub const H2: f64 = 5e-3;

fn flat(p: &[V2; pt::COUNT]) -> [f64; 2 * pt::COUNT] {
    let mut out = [0.0; 2 * pt::COUNT];
    for (i, v) in p.iter().enumerate() {
        out[2 * i] = v[0];
        out[2 * i + 1] = v[1];
    }
    out
}

fn unflat(f: &[f64; 2 * pt::COUNT]) -> [V2; pt::COUNT] {
    let mut out = [[0.0; 2]; pt::COUNT];
    for (i, v) in out.iter_mut().enumerate() {
        *v = [f[2 * i], f[2 * i + 1]];
    }
    out
}

fn axpy6(z: &Z, s: f64, u: &Z) -> Z {
    let mut out = *z;
    for i in 0..6 {
        out[i] += s * u[i];
    }
    out
}

fn norm6(u: &Z) -> f64 {
    u.iter().map(|x| x * x).sum::<f64>().sqrt()
}

impl Reference {
    pub fn new(p: ModelParams) -> Reference {
        let b = |point, mass, inertia, angle| Body {
            point,
            mass,
            inertia,
            angle,
        };
        let bodies = [
            b(pt::ST_ANKLE, p.foot.mass, 0.0, 0),
            b(pt::ST_SHANK, p.shank.mass, p.shank.inertia, 0),
            b(pt::ST_THIGH, p.thigh.mass, p.thigh.inertia, 1),
            b(pt::HIP, p.hip_mass, 0.0, 1),
            b(pt::SW_THIGH, p.thigh.mass, p.thigh.inertia, 2),
            b(pt::SW_SHANK, p.shank.mass, p.shank.inertia, 3),
            b(pt::SW_ANKLE, p.foot.mass, 0.0, 3),
        ];
        Reference { p, bodies }
    }

    pub fn radius(&self) -> f64 {
        self.p.foot.radius
    }

    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }

    /// Gravity vector g (sin ε, −cos ε) in the slope frame.
    pub fn gravity(&self) -> V2 {
        [
            self.p.gravity * self.p.slope.sin(),
            -self.p.gravity * self.p.slope.cos(),
        ]
    }

    /// All named points at a free configuration, by walking the chain: up the stance
    /// leg from its arc centre to the hip, down the swing leg.
    pub fn points(&self, z: &Z) -> [V2; pt::COUNT] {
        let (r, ls, lt) = (self.p.foot.radius, self.p.shank.length, self.p.thigh.length);
        let (cs, ct) = (self.p.shank.com, self.p.thigh.com);
        let (e1, e2, e3, e4) = (e(z[2]), e(z[3]), e(z[4]), e(z[5]));
        let c = [z[0], z[1]];
        // The arc centre is on the shank axis, R above the ankle (towards the knee).
        let ankle = add(c, r, e1);
        let knee = add(ankle, -ls, e1);
        let shank = add(knee, cs, e1);
        let hip = add(knee, -lt, e2);
        let thigh = add(hip, ct, e2);
        let sw_thigh = add(hip, ct, e3);
        let sw_knee = add(hip, lt, e3);
        let sw_shank = add(sw_knee, cs, e4);
        let sw_ankle = add(sw_knee, ls, e4);
        let sw_centre = add(sw_ankle, -r, e4);
        let mut out = [[0.0; 2]; pt::COUNT];
        out[pt::ST_CENTRE] = c;
        out[pt::ST_ANKLE] = ankle;
        out[pt::ST_SHANK] = shank;
        out[pt::ST_KNEE] = knee;
        out[pt::ST_THIGH] = thigh;
        out[pt::HIP] = hip;
        out[pt::SW_THIGH] = sw_thigh;
        out[pt::SW_KNEE] = sw_knee;
        out[pt::SW_SHANK] = sw_shank;
        out[pt::SW_CENTRE] = sw_centre;
        out[pt::SW_ANKLE] = sw_ankle;
        out
    }

    /// Free configuration of a rolling state: C at (x₀ − R φ₁, R).
    pub fn rolling_z(&self, q: &[f64; 4], x0: f64) -> Z {
        let r = self.radius();
        [x0 - r * q[0], r, q[0], q[1], q[2], q[3]]
    }

    /// Free velocity of a rolling state.
    pub fn rolling_u(&self, qd: &[f64; 4]) -> Z {
        [-self.radius() * qd[0], 0.0, qd[0], qd[1], qd[2], qd[3]]
    }

    /// Velocities of every named point: the derivative of the positions along the
    /// straight path z + s·u at s = 0 (finite differences along a unit direction, then
    /// scaled, so the step is the same for slow and fast motions).
    pub fn velocities(&self, z: &Z, u: &Z) -> [V2; pt::COUNT] {
        let n = norm6(u);
        if n == 0.0 {
            return [[0.0; 2]; pt::COUNT];
        }
        let dir = u.map(|x| x / n);
        let d = d1(|s| flat(&self.points(&axpy6(z, s, &dir))), H);
        unflat(&d.map(|x| x * n))
    }

    /// Accelerations of every named point along a rolling motion through (q, q̇, q̈):
    /// along the path z(t) = z + t u + ½t² a (u, a the free velocity and acceleration)
    /// the chain rule gives p̈ = D²p[u, u] + Dp[a], each a directional derivative along a
    /// unit direction (so that a large q̈ or q̇ does not spoil the step): the second
    /// by the 4th-order stencil with step [`H2`], the first as a velocity.
    pub fn accelerations(
        &self,
        q: &[f64; 4],
        qd: &[f64; 4],
        qdd: &[f64; 4],
        x0: f64,
    ) -> [V2; pt::COUNT] {
        let z = self.rolling_z(q, x0);
        let u = self.rolling_u(qd);
        let a = self.rolling_u(qdd);
        let mut out = self.velocities(&z, &a);
        let n = norm6(&u);
        if n > 0.0 {
            let dir = u.map(|x| x / n);
            let dd = unflat(&d2(|s| flat(&self.points(&axpy6(&z, s, &dir))), H2));
            for (o, d) in out.iter_mut().zip(dd.iter()) {
                o[0] += n * n * d[0];
                o[1] += n * n * d[1];
            }
        }
        out
    }

    /// Kinetic energy ½Σ m|v|² + ½Σ I φ̇² at a free configuration and velocity.
    pub fn kinetic_free(&self, z: &Z, u: &Z) -> f64 {
        let v = self.velocities(z, u);
        self.bodies
            .iter()
            .map(|b| {
                let w = u[2 + b.angle];
                let vp = v[b.point];
                0.5 * b.mass * (vp[0] * vp[0] + vp[1] * vp[1]) + 0.5 * b.inertia * w * w
            })
            .sum()
    }

    /// Kinetic energy of a rolling state (independent of x₀).
    pub fn kinetic(&self, q: &[f64; 4], qd: &[f64; 4]) -> f64 {
        self.kinetic_free(&self.rolling_z(q, 0.0), &self.rolling_u(qd))
    }

    /// Potential energy −Σ m g·p of a rolling state with rolling origin x₀.
    pub fn potential(&self, q: &[f64; 4], x0: f64) -> f64 {
        let p = self.points(&self.rolling_z(q, x0));
        let g = self.gravity();
        -self
            .bodies
            .iter()
            .map(|b| b.mass * (g[0] * p[b.point][0] + g[1] * p[b.point][1]))
            .sum::<f64>()
    }

    /// Rolling mass matrix from T by polarisation: M_ii = 2T(eᵢ),
    /// M_ik = T(eᵢ + e_k) − T(eᵢ) − T(e_k).
    pub fn mass_matrix(&self, q: &[f64; 4]) -> [[f64; 4]; 4] {
        let unit = |i: usize| {
            let mut v = [0.0; 4];
            v[i] = 1.0;
            v
        };
        let t1: Vec<f64> = (0..4).map(|i| self.kinetic(q, &unit(i))).collect();
        let mut m = [[0.0; 4]; 4];
        for i in 0..4 {
            m[i][i] = 2.0 * t1[i];
            for k in (i + 1)..4 {
                let mut v = unit(i);
                v[k] = 1.0;
                m[i][k] = self.kinetic(q, &v) - t1[i] - t1[k];
                m[k][i] = m[i][k];
            }
        }
        m
    }

    /// Free (6×6) mass matrix by polarisation of the free kinetic energy.
    pub fn free_mass_matrix(&self, z: &Z) -> [[f64; 6]; 6] {
        let unit = |i: usize| {
            let mut v = [0.0; 6];
            v[i] = 1.0;
            v
        };
        let t1: Vec<f64> = (0..6).map(|i| self.kinetic_free(z, &unit(i))).collect();
        let mut m = [[0.0; 6]; 6];
        for i in 0..6 {
            m[i][i] = 2.0 * t1[i];
            for k in (i + 1)..6 {
                let mut v = unit(i);
                v[k] = 1.0;
                m[i][k] = self.kinetic_free(z, &v) - t1[i] - t1[k];
                m[k][i] = m[i][k];
            }
        }
        m
    }

    /// ∂T/∂q at fixed q̇ (rolling), by finite differences of T.
    pub fn dt_dq(&self, q: &[f64; 4], qd: &[f64; 4]) -> [f64; 4] {
        let mut out = [0.0; 4];
        for i in 0..4 {
            out[i] = d1(
                |s| {
                    let mut qs = *q;
                    qs[i] += s;
                    [self.kinetic(&qs, qd)]
                },
                H,
            )[0];
        }
        out
    }

    /// ∂V/∂q (rolling: x_C moves with φ₁), by finite differences of V.
    pub fn gravity_terms(&self, q: &[f64; 4]) -> [f64; 4] {
        let mut out = [0.0; 4];
        for i in 0..4 {
            out[i] = d1(
                |s| {
                    let mut qs = *q;
                    qs[i] += s;
                    [self.potential(&qs, 0.3)]
                },
                H,
            )[0];
        }
        out
    }

    /// d/dt ∂T/∂q̇ along the motion through (q, q̇, q̈), with ∂T/∂q̇ = M q̇ (T is exactly
    /// quadratic in q̇): d/dt(M q̇) = (D_q̇ M) q̇ + M q̈, the directional derivative of the
    /// polarised M along q̇ taken along the unit direction.
    pub fn ddt_momentum(&self, q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> [f64; 4] {
        let m = self.mass_matrix(q);
        let mut out = [0.0; 4];
        for i in 0..4 {
            for k in 0..4 {
                out[i] += m[i][k] * qdd[k];
            }
        }
        let n = qd.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n == 0.0 {
            return out;
        }
        let dm = d1(
            |s| {
                let mut qs = *q;
                for i in 0..4 {
                    qs[i] += s * qd[i] / n;
                }
                let m = self.mass_matrix(&qs);
                let mut p = [0.0; 4];
                for i in 0..4 {
                    for k in 0..4 {
                        p[i] += m[i][k] * qd[k];
                    }
                }
                p
            },
            H,
        );
        for i in 0..4 {
            out[i] += n * dm[i];
        }
        out
    }

    /// Coriolis/centrifugal terms h = d/dt(∂T/∂q̇) − ∂T/∂q at q̈ = 0.
    pub fn bias(&self, q: &[f64; 4], qd: &[f64; 4]) -> [f64; 4] {
        let a = self.ddt_momentum(q, qd, &[0.0; 4]);
        let b = self.dt_dq(q, qd);
        [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
    }

    /// The Euler–Lagrange operator d/dt ∂L/∂q̇ − ∂L/∂q with L = T − V.
    pub fn euler_lagrange(&self, q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> [f64; 4] {
        let a = self.ddt_momentum(q, qd, qdd);
        let b = self.dt_dq(q, qd);
        let g = self.gravity_terms(q);
        [
            a[0] - b[0] + g[0],
            a[1] - b[1] + g[1],
            a[2] - b[2] + g[2],
            a[3] - b[3] + g[3],
        ]
    }

    /// Linear momentum Σ m v of the bodies in `mask`.
    pub fn momentum(&self, z: &Z, u: &Z, mask: u8) -> V2 {
        let v = self.velocities(z, u);
        let mut out = [0.0; 2];
        for (j, b) in self.bodies.iter().enumerate() {
            if mask & (1 << j) != 0 {
                out[0] += b.mass * v[b.point][0];
                out[1] += b.mass * v[b.point][1];
            }
        }
        out
    }

    /// Angular momentum (counter-clockwise) about the fixed point `about` of the
    /// bodies in `mask`: Σ m (p − o) × v + Σ I φ̇.
    pub fn angular_momentum(&self, z: &Z, u: &Z, about: V2, mask: u8) -> f64 {
        let p = self.points(z);
        let v = self.velocities(z, u);
        let mut out = 0.0;
        for (j, b) in self.bodies.iter().enumerate() {
            if mask & (1 << j) != 0 {
                let r = [p[b.point][0] - about[0], p[b.point][1] - about[1]];
                out += b.mass * cross(r, v[b.point]) + b.inertia * u[2 + b.angle];
            }
        }
        out
    }

    /// Sum of m·a − m·g over all bodies: the ground force on the stance foot.
    pub fn ground_force(&self, q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> V2 {
        let a = self.accelerations(q, qd, qdd, 0.1);
        let g = self.gravity();
        let mut f = [0.0; 2];
        for b in &self.bodies {
            f[0] += b.mass * (a[b.point][0] - g[0]);
            f[1] += b.mass * (a[b.point][1] - g[1]);
        }
        f
    }
}

/// Generalized forces of the joint torques, by virtual work written from the model's
/// definitions (hip h = φ₃ − φ₂, knees κ = φ_thigh − φ_shank): Q = Σ u_j ∂(angle j)/∂q.
pub fn generalized(hip: f64, stance_knee: f64, swing_knee: f64) -> [f64; 4] {
    let dh = [0.0, -1.0, 1.0, 0.0];
    let dk_st = [-1.0, 1.0, 0.0, 0.0];
    let dk_sw = [0.0, 0.0, 1.0, -1.0];
    let mut q = [0.0; 4];
    for i in 0..4 {
        q[i] = hip * dh[i] + stance_knee * dk_st[i] + swing_knee * dk_sw[i];
    }
    q
}

/// Largest absolute entry of a slice.
pub fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}
