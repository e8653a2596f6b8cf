//! The impact maps against impulse-momentum laws computed with the independent
//! reference (tests 5 and 6).
//!
//! An impulsive impact leaves positions unchanged and changes momenta only through the
//! impulses. Each law below says that a sub-system receives no impulsive moment about a
//! fixed point (the only impulses on it act *at* that point, or are internal), so its
//! angular momentum about that point is conserved. Together with the velocity
//! constraints that hold after the impact, the laws listed for each case are as many
//! as the free velocity has components (6), so they *determine* the post-impact
//! velocity: passing them all means the map is the right one, not merely plausible.
//!
//! Heel strike (external impulse only at the new contact P_sw; old stance foot free):
//! - whole walker about P_sw;
//! - old stance leg (thigh + shank + foot) about the hip H (only the hip acts on it);
//! - if the old stance knee is free: old stance shank + foot about its knee;
//! - if the swing knee is free: everything but the swing shank + foot about the swing
//!   knee (the swing shank, pushed by the ground, acts on the rest only at that knee);
//! - constraints: P_sw's material point at rest (2), rigid knees κ̇ = 0 (n).
//!
//! Knee-stop impact (external impulse only at the stance contact P, which keeps rolling):
//! - whole walker about P; swing leg about H;
//! - if the swing knee is free: swing shank + foot about the swing knee;
//! - if the stance knee is free: everything but the stance shank + foot about the stance
//!   knee;
//! - constraints: rolling at P (2), rigid knees κ̇ = 0 (n).
//!
//! Tolerances: the reference's velocities carry ~1e-13 m/s error per unit rate, so
//! momenta (∝ m·|r|·|v|, scale m_tot L² |q̇| ≈ 10 kg·m²/s) are good to ~1e-12; the
//! tests use 1e-10 of that scale (the brief's ~1e-10 relative), and the crate's own
//! closed-form `angular_momentum` is held to the same.

use approx::assert_abs_diff_eq;
use biped_dynamics::{FreeVelocity, Locks, Model, ModelParams, PointFootCompass, Variant};
use proptest::prelude::*;
use std::f64::consts::FRAC_PI_4;

use super::reference::{Reference, V2, Z, body, cross, max_abs, pt};
use super::strategies::{lock_rates, models};

/// Momentum scale m_tot·L²·max|q̇| [kg·m²/s] for relative tolerances.
fn momentum_scale(model: &Model, u: &Z) -> f64 {
    model.total_mass() * model.leg_length().powi(2) * max_abs(&u[2..]).max(1e-3)
}

fn free(u: &Z) -> FreeVelocity {
    FreeVelocity {
        centre: [u[0], u[1]],
        qd: [u[2], u[3], u[4], u[5]],
    }
}

fn to_z(v: &FreeVelocity) -> Z {
    [v.centre[0], v.centre[1], v.qd[0], v.qd[1], v.qd[2], v.qd[3]]
}

/// Velocity of the swing sole's material point below C_sw.
fn swing_sole_velocity(r: &Reference, z: &Z, u: &Z) -> V2 {
    let v = r.velocities(z, u)[pt::SW_CENTRE];
    [v[0] + r.radius() * u[5], v[1]]
}

/// Velocity of the stance sole's material point below C_st.
fn stance_sole_velocity(r: &Reference, z: &Z, u: &Z) -> V2 {
    let v = r.velocities(z, u)[pt::ST_CENTRE];
    [v[0] + r.radius() * u[2], v[1]]
}

/// Me(u⁺ − u⁻) − Jᵀ Λ with the reference's free mass matrix and the Jacobian of the
/// contact material point (velocities are linear in u: column i is the velocity for
/// the unit free velocity eᵢ).
fn impulse_residual(
    r: &Reference,
    z: &Z,
    pre: &Z,
    post: &Z,
    lambda: V2,
    sole: impl Fn(&Reference, &Z, &Z) -> V2,
) -> [f64; 6] {
    let me = r.free_mass_matrix(z);
    let mut out = [0.0; 6];
    for i in 0..6 {
        for k in 0..6 {
            out[i] += me[i][k] * (post[k] - pre[k]);
        }
        let mut e = [0.0; 6];
        e[i] = 1.0;
        let col = sole(r, z, &e);
        out[i] -= col[0] * lambda[0] + col[1] * lambda[1];
    }
    out
}

/// A heel-strike pre-impact state: knees given (flexion κ; a rigid knee sits at one of
/// its stops), the swing thigh ahead, the stance thigh solved by bisection so that the
/// swing sole touches the ground (independent clearance y(C_sw) − R = 0), and rates
/// moving the swing sole down. None if no touching posture exists in the range.
fn touchdown_state(
    r: &Reference,
    k_st: f64,
    k_sw: f64,
    swing_thigh: f64,
    rates: [f64; 4],
    locks: Locks,
) -> Option<([f64; 4], [f64; 4])> {
    let q_of = |st: f64| [st - k_st, st, swing_thigh, swing_thigh - k_sw];
    let clearance = |st: f64| r.points(&r.rolling_z(&q_of(st), 0.0))[pt::SW_CENTRE][1] - r.radius();
    let (mut lo, mut hi) = (-1.4, 0.0);
    if clearance(lo) * clearance(hi) > 0.0 {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if clearance(mid) * clearance(lo) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let q = q_of(0.5 * (lo + hi));
    let mut qd = rates;
    lock_rates(&mut qd, locks);
    let z = r.rolling_z(&q, 0.0);
    let vy = swing_sole_velocity(r, &z, &r.rolling_u(&qd))[1];
    if vy.abs() < 1e-3 {
        return None;
    }
    if vy > 0.0 {
        qd = qd.map(|x| -x);
    }
    Some((q, qd))
}

fn knee_angle(stop: bool, kmax: bool, free_value: f64) -> f64 {
    match (stop, kmax) {
        (true, false) => 0.0,
        (true, true) => FRAC_PI_4,
        (false, _) => free_value,
    }
}

/// All heel-strike checks for one pre-impact state.
fn check_heel_strike(model: &Model, r: &Reference, q: [f64; 4], qd: [f64; 4], rigid: Locks) {
    let x0 = 0.25;
    let z = r.rolling_z(&q, x0);
    let centre_x = z[0];
    let pre = r.rolling_u(&qd);
    let imp = model.heel_strike(&q, &qd, rigid).unwrap();
    let post = to_z(&imp.post);
    let scale = momentum_scale(model, &pre);
    let p = r.points(&z);
    let contact = [p[pt::SW_CENTRE][0], p[pt::SW_CENTRE][1] - r.radius()];

    // Energy never increases (the crate's figure and the reference's T, which agree
    // to ~1e-12 J); the loss is what the crate reports.
    let (t_pre, t_post) = (r.kinetic_free(&z, &pre), r.kinetic_free(&z, &post));
    assert!(t_post <= t_pre + 1e-10, "T rose from {t_pre} to {t_post}");
    assert!(
        imp.energy_loss >= -1e-12 * t_pre,
        "loss {}",
        imp.energy_loss
    );
    assert_abs_diff_eq!(imp.energy_loss, t_pre - t_post, epsilon = 1e-9);

    // The new contact material point is at rest; the old stance foot's contact point
    // moves vertically as reported.
    let v = swing_sole_velocity(r, &z, &post);
    assert_abs_diff_eq!(v[0], 0.0, epsilon = 1e-10);
    assert_abs_diff_eq!(v[1], 0.0, epsilon = 1e-10);
    let v_old = stance_sole_velocity(r, &z, &post);
    assert_abs_diff_eq!(imp.old_contact_vertical_velocity, v_old[1], epsilon = 1e-10);

    // Rigid knees stay rigid (exact constraint rows of the KKT solve: rounding only).
    if rigid.stance {
        assert_abs_diff_eq!(post[3] - post[2], 0.0, epsilon = 1e-12);
    }
    if rigid.swing {
        assert_abs_diff_eq!(post[4] - post[5], 0.0, epsilon = 1e-12);
    }

    // Angular momentum laws (see the module docs).
    let tol = 1e-10 * scale;
    let law = |mask: u8, about: V2| {
        let (a, b) = (
            r.angular_momentum(&z, &pre, about, mask),
            r.angular_momentum(&z, &post, about, mask),
        );
        assert_abs_diff_eq!(a, b, epsilon = tol);
    };
    law(body::ALL, contact);
    law(body::ST_LEG, p[pt::HIP]);
    if !rigid.stance {
        law(body::ST_SHANK | body::ST_FOOT, p[pt::ST_KNEE]);
    }
    if !rigid.swing {
        law(
            body::ALL & !(body::SW_SHANK | body::SW_FOOT),
            p[pt::SW_KNEE],
        );
    }
    // The crate's own angular momentum about the new contact point is conserved too
    // (and equals the reference's).
    let (l_pre, l_post) = (
        model.angular_momentum(&q, centre_x, &free(&pre), contact),
        model.angular_momentum(&q, centre_x, &imp.post, contact),
    );
    assert_abs_diff_eq!(l_pre, l_post, epsilon = tol);
    assert_abs_diff_eq!(
        l_pre,
        r.angular_momentum(&z, &pre, contact, body::ALL),
        epsilon = tol
    );

    // Impulse balance: linear momentum changes by the contact impulse, and
    // Me Δu = Jᵀ Λ + (knee rows)ᵀ μ: zero residual on (x_C, y_C), and on a rigid
    // knee's pair of angles equal and opposite (a couple), zero on a free knee's.
    let dp = {
        let (a, b) = (
            r.momentum(&z, &pre, body::ALL),
            r.momentum(&z, &post, body::ALL),
        );
        [b[0] - a[0], b[1] - a[1]]
    };
    let ptol = 1e-10 * model.total_mass() * model.leg_length() * max_abs(&pre[2..]);
    assert_abs_diff_eq!(dp[0], imp.contact_impulse[0], epsilon = ptol);
    assert_abs_diff_eq!(dp[1], imp.contact_impulse[1], epsilon = ptol);
    let res = impulse_residual(r, &z, &pre, &post, imp.contact_impulse, swing_sole_velocity);
    let rtol = 1e-9 * scale;
    assert_abs_diff_eq!(res[0], 0.0, epsilon = rtol);
    assert_abs_diff_eq!(res[1], 0.0, epsilon = rtol);
    assert_abs_diff_eq!(res[2] + res[3], 0.0, epsilon = rtol);
    assert_abs_diff_eq!(res[4] + res[5], 0.0, epsilon = rtol);
    if !rigid.stance {
        assert_abs_diff_eq!(res[2], 0.0, epsilon = rtol);
    }
    if !rigid.swing {
        assert_abs_diff_eq!(res[4], 0.0, epsilon = rtol);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Test 5: heel strike over random touchdown states, knees free or rigid at either
    /// stop. Kinetic energy never increases; the new contact point is at rest; the
    /// momentum laws and the impulse balance hold.
    #[test]
    fn heel_strike_obeys_the_impulse_momentum_laws(
        st_rigid in any::<bool>(), sw_rigid in any::<bool>(),
        st_max in any::<bool>(), sw_max in any::<bool>(),
        k_st in 0.0f64..FRAC_PI_4, k_sw in 0.0f64..FRAC_PI_4,
        swing_thigh in 0.05f64..0.8, rates in proptest::array::uniform4(-3.0f64..3.0),
    ) {
        let (model, r) = models();
        let rigid = Locks { stance: st_rigid, swing: sw_rigid };
        let (k_st, k_sw) = (knee_angle(st_rigid, st_max, k_st), knee_angle(sw_rigid, sw_max, k_sw));
        let state = touchdown_state(&r, k_st, k_sw, swing_thigh, rates, rigid);
        prop_assume!(state.is_some());
        let (q, qd) = state.unwrap();
        check_heel_strike(&model, &r, q, qd, rigid);
    }

    /// Test 5 with rigid straight legs: the compass-gait heel strike (the knee-locked
    /// variant's map), also for the point-foot compass gait with massless shanks,
    /// where the free mass matrix alone is singular.
    #[test]
    fn rigid_heel_strike_conserves_angular_momentum(
        swing_thigh in 0.05f64..0.8, rates in proptest::array::uniform4(-3.0f64..3.0),
        point_foot in any::<bool>(),
    ) {
        let p = if point_foot {
            ModelParams::point_foot_compass(&PointFootCompass { leg_length: 0.66, hip_mass: 4.0, leg_mass: 1.0, com_from_hip: 0.2, leg_inertia: 0.01, gravity: 9.81, slope: 0.03 })
        } else {
            ModelParams::default()
        };
        let model = p.check(Variant::KneeLocked).unwrap();
        let r = Reference::new(p);
        let state = touchdown_state(&r, 0.0, 0.0, swing_thigh, rates, Locks::BOTH);
        prop_assume!(state.is_some());
        let (q, qd) = state.unwrap();
        // Straight rigid legs touch down in the mirror posture.
        assert_abs_diff_eq!(q[1] + q[2], 0.0, epsilon = 1e-12);
        check_heel_strike(&model, &r, q, qd, Locks::BOTH);
    }

    /// Test 6: knee-stop impact. The hitting knee (stance or swing, at the extension
    /// or the flexion stop, closing) and the other knee if it is locked get κ̇ = 0;
    /// energy never increases; the stance contact keeps rolling and the reported
    /// ground impulse is the change of linear momentum; the momentum laws hold; the
    /// reported knee impulses are the couples that change the shanks' angular momenta.
    #[test]
    fn knee_stop_impact_obeys_the_impulse_momentum_laws(
        hit_swing in any::<bool>(), hit_max in any::<bool>(),
        other_locked in any::<bool>(), other_max in any::<bool>(),
        thighs in proptest::array::uniform2(-0.8f64..0.8), other_k in 0.0f64..FRAC_PI_4,
        rates in proptest::array::uniform4(-3.0f64..3.0),
    ) {
        let (model, r) = models();
        let rigid = if hit_swing {
            Locks { stance: other_locked, swing: true }
        } else {
            Locks { stance: true, swing: other_locked }
        };
        let k_hit = knee_angle(true, hit_max, 0.0);
        let k_other = knee_angle(other_locked, other_max, other_k);
        let (k_st, k_sw) = if hit_swing { (k_other, k_hit) } else { (k_hit, k_other) };
        let q = [thighs[0] - k_st, thighs[0], thighs[1], thighs[1] - k_sw];
        // Rates: the other knee consistent with its lock, the hitting knee closing.
        let mut qd = rates;
        lock_rates(&mut qd, Locks { stance: hit_swing && other_locked, swing: !hit_swing && other_locked });
        let (thigh, shank) = if hit_swing { (2, 3) } else { (1, 0) };
        let closing = |qd: &[f64; 4]| {
            let kd = qd[thigh] - qd[shank];
            if hit_max { kd } else { -kd }
        };
        if closing(&qd) < 0.0 {
            qd[shank] = 2.0 * qd[thigh] - qd[shank];
        }
        prop_assume!(closing(&qd) > 1e-3);

        let imp = model.knee_stop_impact(&q, &qd, rigid).unwrap();
        let x0 = -0.1;
        let z = r.rolling_z(&q, x0);
        let pre = r.rolling_u(&qd);
        let post = r.rolling_u(&imp.qd);
        let p = r.points(&z);
        let contact = [z[0], 0.0];

        if rigid.stance {
            assert_abs_diff_eq!(imp.qd[1] - imp.qd[0], 0.0, epsilon = 1e-12);
        }
        if rigid.swing {
            assert_abs_diff_eq!(imp.qd[2] - imp.qd[3], 0.0, epsilon = 1e-12);
        }
        let (t_pre, t_post) = (r.kinetic_free(&z, &pre), r.kinetic_free(&z, &post));
        prop_assert!(t_post <= t_pre + 1e-10, "T rose from {} to {}", t_pre, t_post);
        prop_assert!(imp.energy_loss >= -1e-12 * t_pre);
        assert_abs_diff_eq!(imp.energy_loss, t_pre - t_post, epsilon = 1e-9);

        let scale = momentum_scale(&model, &pre);
        let tol = 1e-10 * scale;
        let law = |mask: u8, about: V2| {
            let (a, b) = (
                r.angular_momentum(&z, &pre, about, mask),
                r.angular_momentum(&z, &post, about, mask),
            );
            assert_abs_diff_eq!(a, b, epsilon = tol);
        };
        law(body::ALL, contact);
        law(body::SW_LEG, p[pt::HIP]);
        if !rigid.swing {
            law(body::SW_SHANK | body::SW_FOOT, p[pt::SW_KNEE]);
        }
        if !rigid.stance {
            law(body::ALL & !(body::ST_SHANK | body::ST_FOOT), p[pt::ST_KNEE]);
        }

        // Ground impulse = change of linear momentum.
        let (a, b) = (r.momentum(&z, &pre, body::ALL), r.momentum(&z, &post, body::ALL));
        let ptol = 1e-10 * model.total_mass() * model.leg_length() * max_abs(&pre[2..]);
        assert_abs_diff_eq!(b[0] - a[0], imp.contact_impulse[0], epsilon = ptol);
        assert_abs_diff_eq!(b[1] - a[1], imp.contact_impulse[1], epsilon = ptol);

        // Knee impulses μ (work-conjugate to κ, like a knee torque): the swing shank +
        // foot about the swing knee changes by −μ_sw; the stance shank + foot about the
        // stance knee by (P − K_st) × Λ − μ_st.
        let dl = |mask: u8, about: V2| {
            r.angular_momentum(&z, &post, about, mask) - r.angular_momentum(&z, &pre, about, mask)
        };
        if rigid.swing {
            let d = dl(body::SW_SHANK | body::SW_FOOT, p[pt::SW_KNEE]);
            assert_abs_diff_eq!(d, -imp.knee_impulse[1], epsilon = tol);
        } else {
            prop_assert_eq!(imp.knee_impulse[1], 0.0);
        }
        if rigid.stance {
            let k = p[pt::ST_KNEE];
            let arm = [contact[0] - k[0], contact[1] - k[1]];
            let d = dl(body::ST_SHANK | body::ST_FOOT, k);
            assert_abs_diff_eq!(d, cross(arm, imp.contact_impulse) - imp.knee_impulse[0], epsilon = tol);
        } else {
            prop_assert_eq!(imp.knee_impulse[0], 0.0);
        }
    }

    /// The crate's closed-form angular momentum equals the reference's for arbitrary
    /// free velocities and reference points (1e-10 of the momentum scale).
    #[test]
    fn angular_momentum_matches_the_reference(
        q in super::strategies::config(), u in proptest::array::uniform6(-3.0f64..3.0),
        about in proptest::array::uniform2(-1.0f64..1.0), x0 in -1.0f64..1.0,
    ) {
        let (model, r) = models();
        let z = r.rolling_z(&q, x0);
        let mine = r.angular_momentum(&z, &u, about, body::ALL);
        let theirs = model.angular_momentum(&q, z[0], &free(&u), about);
        assert_abs_diff_eq!(mine, theirs, epsilon = 1e-10 * momentum_scale(&model, &u));
    }
}
