//! The hand-written continuous dynamics against the independent reference: kinematics,
//! mass matrix (from ½Σm v² + ½ΣIω² by polarisation), Coriolis and gravity terms,
//! the Euler–Lagrange residual of the solved accelerations, locked knees and their stop
//! torques, and the ground force.
//!
//! Error budget of the reference (see `reference::H`): velocities are 4th-order central
//! differences of positions with a unit-direction step of 1e-3, accurate to ~1e-13 m/s
//! per unit rate; T and M inherit ~1e-13 relative error. Terms that need a second
//! numerical derivative (∂T/∂q, d/dt ∂T/∂q̇) amplify the rounding noise of T
//! (~1e-12 J per (rad/s)²) by ~1.5/h, to ~1e-8 N·m at the fastest states. Measured worst
//! cases over a 500-state sweep (`report_error_magnitudes`) are quoted beside each
//! tolerance; every tolerance leaves a margin of ≥ 10 over them and is still 1e-7 or
//! less of the magnitude of the compared terms, so a wrong term (any missing
//! coefficient is ≥ 1e-3 of the total) fails.

use approx::assert_abs_diff_eq;
use biped_dynamics::{JointTorques, Locks, Model};
use nalgebra::Matrix4;
use proptest::prelude::*;

use super::reference::{Reference, cross, generalized, max_abs, pt};
use super::strategies::{config, lock_rates, locks, models, rates, torques};

fn sub4(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
}

/// Residual of the crate's equations of motion under the independent Euler–Lagrange
/// operator: EL(q, q̇, q̈) − Q(u).
fn el_residual(
    r: &Reference,
    q: &[f64; 4],
    qd: &[f64; 4],
    qdd: &[f64; 4],
    u: &JointTorques,
) -> [f64; 4] {
    let el = r.euler_lagrange(q, qd, qdd);
    sub4(&el, &generalized(u.hip, u.stance_knee, u.swing_knee))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Every named point of the crate's pose, and the velocities it reports, equal the
    /// independent chain walk (positions are closed-form in both: 1e-14 m covers
    /// rounding; velocities carry the reference's FD error ~1e-13 m/s: 1e-10).
    #[test]
    fn kinematics_match_the_reference(q in config(), qd in rates(), x0 in -1.0f64..1.0) {
        let (model, r) = models();
        assert_abs_diff_eq!(model.total_mass(), r.total_mass(), epsilon = 1e-14);
        let centre_x = x0 - model.foot_radius() * q[0];
        let z = r.rolling_z(&q, x0);
        let mine = r.points(&z);
        let pose = model.pose(&q, centre_x);
        let pairs = [
            (pose.hip, pt::HIP),
            (pose.stance_knee, pt::ST_KNEE),
            (pose.swing_knee, pt::SW_KNEE),
            (pose.stance_ankle, pt::ST_ANKLE),
            (pose.swing_ankle, pt::SW_ANKLE),
            (pose.stance_centre, pt::ST_CENTRE),
            (pose.swing_centre, pt::SW_CENTRE),
        ];
        for (theirs, idx) in pairs {
            assert_abs_diff_eq!(theirs[0], mine[idx][0], epsilon = 1e-14);
            assert_abs_diff_eq!(theirs[1], mine[idx][1], epsilon = 1e-14);
        }
        assert_abs_diff_eq!(pose.contact[0], centre_x, epsilon = 1e-15);
        assert_abs_diff_eq!(pose.contact[1], 0.0, epsilon = 1e-15);
        let r_ = model.foot_radius();
        assert_abs_diff_eq!(model.swing_clearance(&q), mine[pt::SW_CENTRE][1] - r_, epsilon = 1e-14);
        assert_abs_diff_eq!(model.swing_lead(&q), mine[pt::SW_CENTRE][0] - centre_x, epsilon = 1e-14);
        assert_abs_diff_eq!(model.hip_height(&q), mine[pt::HIP][1], epsilon = 1e-14);
        assert_eq!(Model::theta(&q), q[1] - q[2]);

        let v = r.velocities(&z, &r.rolling_u(&qd));
        let vh = model.hip_velocity(&q, &qd);
        assert_abs_diff_eq!(vh[0], v[pt::HIP][0], epsilon = 1e-10);
        assert_abs_diff_eq!(vh[1], v[pt::HIP][1], epsilon = 1e-10);
        // The swing sole's material point below C_sw: v_Csw + φ̇₄ ẑ × (0, −R).
        let vc = v[pt::SW_CENTRE];
        let vs = model.swing_contact_velocity(&q, &qd);
        assert_abs_diff_eq!(vs[0], vc[0] + r_ * qd[3], epsilon = 1e-10);
        assert_abs_diff_eq!(vs[1], vc[1], epsilon = 1e-10);
        // The stance sole's material point at P is at rest (rolling), by construction
        // of the reference's free velocity: v_C + φ̇₁ ẑ × (0, −R) = 0.
        let vp = [v[pt::ST_CENTRE][0] + r_ * qd[0], v[pt::ST_CENTRE][1]];
        assert_abs_diff_eq!(vp[0], 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(vp[1], 0.0, epsilon = 1e-12);
        // ω of model §6 from the reference's hip position and velocity.
        let rr = [mine[pt::HIP][0] - centre_x, mine[pt::HIP][1]];
        let omega = -cross(rr, v[pt::HIP]) / (rr[0] * rr[0] + rr[1] * rr[1]);
        assert_abs_diff_eq!(model.omega(&q, &qd), omega, epsilon = 1e-10);
    }

    /// Test 1: M(q) equals the Hessian in q̇ of the independent kinetic energy, and T
    /// agrees. Measured worst |ΔM| ≈ 6e-13 kg·m²; tolerance 1e-10
    /// (entries are 0.01–2.5 kg·m²). M is symmetric to the last bit (the code mirrors
    /// it) and positive definite: nalgebra's Cholesky succeeds, and the smallest
    /// eigenvalue stays above 1e-4 kg·m² (the shank's own inertia scale is 4.5e-3).
    #[test]
    fn mass_matrix_is_the_hessian_of_the_kinetic_energy(q in config(), qd in rates()) {
        let (model, r) = models();
        let m = model.mass_matrix(&q);
        let mine = r.mass_matrix(&q);
        for i in 0..4 {
            for k in 0..4 {
                assert_abs_diff_eq!(m[i][k], mine[i][k], epsilon = 1e-10);
                assert_eq!(m[i][k], m[k][i]);
            }
        }
        let mm = Matrix4::from_fn(|i, k| m[i][k]);
        prop_assert!(mm.cholesky().is_some());
        let min_eig = mm.symmetric_eigenvalues().min();
        prop_assert!(min_eig > 1e-4, "smallest eigenvalue {min_eig}");
        // T = ½ q̇ᵀMq̇ against ½Σmv² + ½ΣIω² directly (1e-10 J of ~10 J).
        assert_abs_diff_eq!(model.kinetic_energy(&q, &qd), r.kinetic(&q, &qd), epsilon = 1e-10);
    }

    /// The free-base 6×6 mass matrix (used by the impact maps) against the polarised
    /// free kinetic energy, and `free_kinetic_energy` against ½Σmv² + ½ΣIω²
    /// (same error budget as the rolling M: 1e-10).
    #[test]
    fn free_mass_matrix_matches(q in config(), u in proptest::array::uniform6(-3.0f64..3.0)) {
        let (model, r) = models();
        let me = model.free_mass_matrix(&q);
        let z = r.rolling_z(&q, 0.2);
        let mine = r.free_mass_matrix(&z);
        for i in 0..6 {
            for k in 0..6 {
                assert_abs_diff_eq!(me[i][k], mine[i][k], epsilon = 1e-10);
            }
        }
        let v = biped_dynamics::FreeVelocity { centre: [u[0], u[1]], qd: [u[2], u[3], u[4], u[5]] };
        assert_abs_diff_eq!(model.free_kinetic_energy(&q, &v), r.kinetic_free(&z, &u), epsilon = 1e-10);
    }

    /// Test 2a: Coriolis/centrifugal terms h = d/dt(Mq̇) − ∂T/∂q at q̈ = 0 and gravity
    /// G = ∂V/∂q (with x_C = x₀ − Rφ₁), both from the independent T and V.
    /// Measured worst |Δh| ≈ 7e-9 N·m, |ΔG| ≈ 1.2e-11 N·m (|h| up to ~30, |G| up to
    /// ~13); tolerances 1e-7 and 1e-9. V itself: closed-form in both, 1e-12 J.
    #[test]
    fn bias_and_gravity_match(q in config(), qd in rates(), x0 in -1.0f64..1.0) {
        let (model, r) = models();
        let h = model.bias(&q, &qd);
        let mine = r.bias(&q, &qd);
        for i in 0..4 {
            assert_abs_diff_eq!(h[i], mine[i], epsilon = 1e-7);
        }
        let g = model.gravity_terms(&q);
        let mine = r.gravity_terms(&q);
        for i in 0..4 {
            assert_abs_diff_eq!(g[i], mine[i], epsilon = 1e-9);
        }
        let centre_x = x0 - model.foot_radius() * q[0];
        assert_abs_diff_eq!(model.potential_energy(&q, centre_x), r.potential(&q, x0), epsilon = 1e-12);
    }

    /// Test 2b: the crate's q̈ (no locks, random torques) satisfies the independent
    /// Euler–Lagrange equations d/dt ∂L/∂q̇ − ∂L/∂q = Q(u), with Q from the model's
    /// joint-angle definitions by virtual work. Measured worst residual ≈ 7e-9 N·m
    /// (q̈ up to ~1e3 rad/s², terms up to ~60 N·m); tolerance 1e-7.
    #[test]
    fn euler_lagrange_residual_vanishes(q in config(), qd in rates(), u in torques()) {
        let (model, r) = models();
        let acc = model.accelerations(&q, &qd, &u, Locks::NONE).unwrap();
        let res = el_residual(&r, &q, &qd, &acc.qdd, &u);
        prop_assert!(max_abs(&res) < 1e-7, "EL residual {res:?}");
        prop_assert_eq!(acc.stance_stop_torque, 0.0);
        prop_assert_eq!(acc.swing_stop_torque, 0.0);
        // The crate's own generalized forces are the virtual-work ones, and the power
        // Q·q̇ equals Σ u·(joint rate).
        let qg = u.generalized();
        let mine = generalized(u.hip, u.stance_knee, u.swing_knee);
        for i in 0..4 {
            assert_abs_diff_eq!(qg[i], mine[i], epsilon = 1e-15);
        }
        let power: f64 = (0..4).map(|i| mine[i] * qd[i]).sum();
        assert_abs_diff_eq!(u.power(&qd).0, power, epsilon = 1e-12);
    }

    /// Test 3: with knees locked (any combination) and rates that satisfy the locks,
    /// q̈ keeps every locked κ̈ = 0, and the full 4-DOF independent equations hold with
    /// the reported stop torques: EL − Q = Aᵀλ = (−λ_st, λ_st, λ_sw, −λ_sw), zero rows
    /// for free knees. Measured worst 6e-9 N·m, tolerance 1e-7 (stop torques are up to
    /// ~10 N·m); κ̈ = 0 is exact in the
    /// reduced solve (1e-12 rad/s² allows for rounding).
    #[test]
    fn locked_knees_hold_with_the_reported_stop_torques(
        q in config(), qd in rates(), u in torques(), lk in locks()
    ) {
        let (model, r) = models();
        let mut qd = qd;
        lock_rates(&mut qd, lk);
        let acc = model.accelerations(&q, &qd, &u, lk).unwrap();
        // The integrator's right-hand side uses the q̈-only entry point: same numbers.
        prop_assert_eq!(model.segment_accelerations(&q, &qd, &u, lk).unwrap(), acc.qdd);
        if lk.stance {
            assert_abs_diff_eq!(acc.qdd[1] - acc.qdd[0], 0.0, epsilon = 1e-12);
        }
        if lk.swing {
            assert_abs_diff_eq!(acc.qdd[2] - acc.qdd[3], 0.0, epsilon = 1e-12);
        }
        let res = el_residual(&r, &q, &qd, &acc.qdd, &u);
        let l_st = if lk.stance { acc.stance_stop_torque } else { 0.0 };
        let l_sw = if lk.swing { acc.swing_stop_torque } else { 0.0 };
        let expect = [-l_st, l_st, l_sw, -l_sw];
        for i in 0..4 {
            assert_abs_diff_eq!(res[i], expect[i], epsilon = 1e-7);
        }
        if !lk.stance {
            prop_assert_eq!(acc.stance_stop_torque, 0.0);
        }
        if !lk.swing {
            prop_assert_eq!(acc.swing_stop_torque, 0.0);
        }
    }

    /// Test 4: the ground force equals Σ m a − m g, with every mass's acceleration
    /// from the second time derivative of the independent positions along the motion
    /// (crate's q̈, any locks; p̈ = D²p[u,u] + Dp[a] by directional differences).
    /// Measured worst error ≈ 2.4e-9 N; tolerance 1e-7 N on forces of ~10–100 N.
    #[test]
    fn ground_force_is_the_momentum_balance(q in config(), qd in rates(), u in torques(), lk in locks()) {
        let (model, r) = models();
        let mut qd = qd;
        lock_rates(&mut qd, lk);
        let acc = model.accelerations(&q, &qd, &u, lk).unwrap();
        let f = r.ground_force(&q, &qd, &acc.qdd);
        assert_abs_diff_eq!(acc.tangential_force, f[0], epsilon = 1e-7);
        assert_abs_diff_eq!(acc.normal_force, f[1], epsilon = 1e-7);
    }
}

/// A static check with a closed-form answer: standing straight and still on level
/// ground (ε = 0, both legs vertical), every acceleration is zero and the ground
/// carries the whole weight; with the knees free the straight legs are in an
/// unstable equilibrium, still with zero acceleration.
#[test]
fn standing_still_carries_the_weight() {
    let p = biped_dynamics::ModelParams {
        slope: 0.0,
        ..Default::default()
    };
    let model = p.check(biped_dynamics::Variant::KneeFree).unwrap();
    let q = [0.0; 4];
    for lk in [Locks::NONE, Locks::BOTH] {
        let acc = model
            .accelerations(&q, &[0.0; 4], &JointTorques::ZERO, lk)
            .unwrap();
        for a in acc.qdd {
            // Exact zeros: sin 0 = 0 in every gravity term.
            assert_eq!(a, 0.0);
        }
        assert_abs_diff_eq!(acc.normal_force, 6.04 * 9.81, epsilon = 1e-12);
        assert_abs_diff_eq!(acc.tangential_force, 0.0, epsilon = 1e-12);
    }
}

/// The reduced solve agrees with solving the full 4×4 system M q̈ = Q − h − G by an
/// independent LU (nalgebra) when no knee is locked (1e-9 rad/s² of up to ~1e2).
#[test]
fn unlocked_solve_matches_nalgebra_lu() {
    let (model, _) = models();
    let mut s = super::strategies::Sweep(7);
    for _ in 0..200 {
        let (q, qd) = (s.config(), s.rates());
        let u = JointTorques {
            hip: s.uniform(-5.0, 5.0),
            stance_knee: s.uniform(-5.0, 5.0),
            swing_knee: s.uniform(-5.0, 5.0),
        };
        let m = model.mass_matrix(&q);
        let h = model.bias(&q, &qd);
        let g = model.gravity_terms(&q);
        let qg = u.generalized();
        let rhs = nalgebra::Vector4::from_fn(|i, _| qg[i] - h[i] - g[i]);
        let x = Matrix4::from_fn(|i, k| m[i][k]).lu().solve(&rhs).unwrap();
        let acc = model.accelerations(&q, &qd, &u, Locks::NONE).unwrap();
        for i in 0..4 {
            assert_abs_diff_eq!(acc.qdd[i], x[i], epsilon = 1e-9);
        }
    }
}
