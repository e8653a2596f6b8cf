//! The Poincaré section: the walker's state right after a heel strike, in minimal
//! coordinates.
//!
//! # Coordinates
//!
//! For both variants the section state is
//!
//! x = (θ, φ̇_st, φ̇_sw) = (inter-thigh angle, stance-thigh rate, swing-thigh rate),
//!
//! read right after the impact and the leg swap (model §6: θ = φ_thigh,st − φ_thigh,sw).
//!
//! # Why three coordinates are complete
//!
//! The full hybrid state after a heel strike is (q ∈ ℝ⁴, q̇ ∈ ℝ⁴, the rolling origin, the
//! two knee lock states, time, the controller phase). Of these:
//!
//! * **time** does not enter: the passive walker is autonomous and the intermittent
//!   controller (model §7) measures every time from the step start t_n;
//! * **the rolling origin** only translates the walker along the slope, and nothing in the
//!   dynamics, the guards or the controller depends on x;
//! * **the controller phase** is reset by `begin_step` from the state itself (Flex, or
//!   Coast/Extend after a stumble; the hip pulse from τ);
//! * **the knees** are both at their extension stops: in the knee-locked variant by
//!   definition; in the knee-free variant because the new stance knee is the old swing knee,
//!   which extends and locks before touchdown on every gait this crate analyses, and the new
//!   swing knee is the old stance knee, held at its stop (model §4: a knee at a stop is latched
//!   through the impact, so its rate is the thigh's afterwards). [`encode`] checks this and
//!   returns [`AnalysisError::OffSection`] when it does not hold: a gait whose swing knee is
//!   still free at touchdown lives on a different (7-dimensional) chart, outside this crate;
//! * with both knees locked, φ_shank = φ_thigh − κ_min and φ̇_shank = φ̇_thigh: the
//!   configuration is (φ_st, φ_sw) and the rates are (φ̇_st, φ̇_sw);
//! * **the contact constraint** removes one configuration coordinate: both feet are on the
//!   ground. In the knee-locked variant the section is the simulator's guard
//!   φ_st + φ_sw = 0 (model §4), so φ_st = θ/2 and φ_sw = −θ/2 exactly. In the knee-free
//!   variant the section is the swing foot's contact y(C_sw) = R; with straight legs
//!   (κ_min = 0) that is again φ_st = −φ_sw = θ/2, and for a bent stop (κ_min ≠ 0) the
//!   stance-thigh angle solving the contact condition is found by Newton's method from θ/2
//!   ([`decode`]).
//!
//! So the step-to-step map acts on x ∈ ℝ³ for both variants; for the point-foot compass
//! gait this is the classic (θ, θ̇_st, θ̇_sw) section. The integration test
//! `tests/gait` checks completeness numerically: mapping a simulated post-impact state
//! through `decode(encode(·))` reproduces the simulator's next heel strike.
//!
//! # The δ offset (model §5, revision 5)
//!
//! A simulated knee-free step ends with the new swing sole at c = −δ (the walker drops by
//! the located contact tolerance δ = 1e-9 m at the touchdown, model §4), while [`decode`]
//! puts it on the ground, c = 0. So the map of [`crate::map`] and a simulated walk from
//! the same section state differ by about 1e-8 (θ_n, ω_n): a fixed point of the map is a
//! gait of the simulator to that accuracy, and a comparison of a map with a walk is
//! held to it, not to the map's own 1e-11.

use biped_dynamics::{FullState, Knees, Model, Variant, WalkerState};
use nalgebra::Vector3;

use crate::error::AnalysisError;

/// A section state x = (θ, φ̇_st, φ̇_sw) [rad, rad/s, rad/s].
pub type SectionState = Vector3<f64>;

/// Names of the three section coordinates, in order.
pub const COORDINATE_NAMES: [&str; 3] = ["theta", "stance_thigh_rate", "swing_thigh_rate"];

/// The section coordinates of a post-heel-strike state (see the module docs).
///
/// Fails with [`AnalysisError::OffSection`] if, in the knee-free variant, a knee is not at
/// its extension stop.
pub fn encode(model: &Model, state: &WalkerState) -> Result<SectionState, AnalysisError> {
    if model.variant() == Variant::KneeFree && state.knees != Knees::STRAIGHT {
        return Err(AnalysisError::OffSection {
            reason: format!(
                "knee-free heel strike with knees {:?} (both must be at their extension stops)",
                state.knees
            ),
        });
    }
    Ok(Vector3::new(state.theta(), state.qd[1], state.qd[2]))
}

/// The full post-heel-strike state of section state `x` (time 0, the stance contact at
/// x = 0, both knees at their extension stops).
///
/// Fails with [`AnalysisError::OffSection`] for a non-finite x, θ outside (0, π), or (knee
/// free, bent stop) a posture whose contact condition has no solution near θ/2.
pub fn decode(model: &Model, x: &SectionState) -> Result<WalkerState, AnalysisError> {
    let theta = x[0];
    if !x.iter().all(|v| v.is_finite()) {
        return Err(AnalysisError::OffSection {
            reason: format!("non-finite section state {:?}", x.as_slice()),
        });
    }
    if !(theta > 0.0 && theta < std::f64::consts::PI) {
        return Err(AnalysisError::OffSection {
            reason: format!("θ = {theta} is not in (0, π): no step posture"),
        });
    }
    let kmin = model.params().knee.min;
    let stance = match model.variant() {
        Variant::KneeLocked => 0.5 * theta,
        Variant::KneeFree => contact_stance_angle(model, theta)?,
    };
    let swing = stance - theta;
    let full = FullState {
        angles: [stance, stance - kmin, swing, swing - kmin],
        rates: [x[1], x[1], x[2], x[2]],
    };
    if model.variant() == Variant::KneeLocked {
        // The knee-locked section is the compass guard φ_st + φ_sw = 0 (model §4), where
        // a knee offset may leave the swing sole below the ground (ignored knee-locked):
        // not a full-state start of model §5, so the state is written directly.
        let q = [stance - kmin, stance, swing, swing - kmin];
        return Ok(WalkerState {
            t: 0.0,
            q,
            qd: [x[1], x[1], x[2], x[2]],
            roll_origin: model.foot_radius() * q[0],
            knees: Knees::STRAIGHT,
        });
    }
    // Knee-free: a full-state start (model §5), which a knee offset requires (the (θ, ω)
    // start is refused then). Its checks hold on the section: knees at κ_min with rigid
    // rates, the swing sole on the ground.
    let state =
        WalkerState::from_full_state(model, &full).map_err(|e| AnalysisError::OffSection {
            reason: format!(
                "section state {:?} is not a valid full state: {e}",
                x.as_slice()
            ),
        })?;
    debug_assert_eq!(state.knees, Knees::STRAIGHT);
    Ok(state)
}

/// The post-impact thigh angles (φ_st, φ_sw) of section state `x` (a convenience for
/// plots and reports).
pub fn thigh_angles(model: &Model, x: &SectionState) -> Result<(f64, f64), AnalysisError> {
    let s = decode(model, x)?;
    Ok((s.q[1], s.q[2]))
}

/// Stance-thigh angle s with the swing foot on the ground, y(C_sw) = R, for inter-thigh
/// angle θ and both knees at κ_min (knee-free section).
fn contact_stance_angle(model: &Model, theta: f64) -> Result<f64, AnalysisError> {
    let kmin = model.params().knee.min;
    let clearance = |s: f64| {
        let w = s - theta;
        model.swing_clearance(&[s - kmin, s, w, w - kmin])
    };
    let mut s = 0.5 * theta;
    if kmin == 0.0 {
        // Straight equal legs: the mirror posture is exact.
        return Ok(s);
    }
    for _ in 0..50 {
        let f = clearance(s);
        if f.abs() <= 1e-15 {
            return Ok(s);
        }
        let h = 1e-7;
        let df = (clearance(s + h) - clearance(s - h)) / (2.0 * h);
        if !(df.is_finite() && df.abs() > 1e-12) {
            break;
        }
        let ds = f / df;
        s -= ds;
        if ds.abs() <= 4.0 * f64::EPSILON * s.abs().max(1.0) {
            return Ok(s);
        }
    }
    Err(AnalysisError::OffSection {
        reason: format!("no two-foot contact posture found for θ = {theta} (κ_min = {kmin})"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use biped_dynamics::{KneeState, ModelParams};
    use proptest::prelude::*;

    fn model(variant: Variant, kmin: f64) -> Model {
        let mut p = ModelParams::default();
        p.knee.min = kmin;
        p.check(variant).unwrap()
    }

    proptest! {
        #[test]
        fn decode_then_encode_is_the_identity(
            theta in 0.05f64..1.2,
            a in -2.0f64..0.5,
            b in -2.0f64..2.0,
            free in any::<bool>(),
            kmin in prop_oneof![Just(0.0), -0.2f64..0.2],
        ) {
            let variant = if free { Variant::KneeFree } else { Variant::KneeLocked };
            let m = model(variant, kmin);
            let x = Vector3::new(theta, a, b);
            let s = decode(&m, &x).unwrap();
            let y = encode(&m, &s).unwrap();
            // θ is recomputed as φ_st − φ_sw: exact up to one rounding of the subtraction.
            prop_assert!((y[0] - x[0]).abs() <= 4.0 * f64::EPSILON);
            prop_assert_eq!(y[1], x[1]);
            prop_assert_eq!(y[2], x[2]);
            // Knees at κ_min with rigid rates.
            // (one rounding in φ_shank = φ_thigh − κ_min)
            prop_assert!((s.q[1] - s.q[0] - kmin).abs() <= 4.0 * f64::EPSILON);
            prop_assert!((s.q[2] - s.q[3] - kmin).abs() <= 4.0 * f64::EPSILON);
            prop_assert_eq!(s.qd[0], s.qd[1]);
            prop_assert_eq!(s.qd[3], s.qd[2]);
            if free {
                // Both feet on the ground (the knee-free section).
                prop_assert!(m.swing_clearance(&s.q).abs() < 1e-13);
            } else {
                // The knee-locked guard φ_st + φ_sw = 0.
                prop_assert!((s.q[1] + s.q[2]).abs() <= 2.0 * f64::EPSILON);
            }
        }
    }

    #[test]
    fn off_section_states_are_rejected() {
        let m = model(Variant::KneeFree, 0.0);
        for theta in [0.0, -0.3, f64::NAN, 3.2] {
            let e = decode(&m, &Vector3::new(theta, -1.0, -1.0)).unwrap_err();
            assert!(matches!(e, AnalysisError::OffSection { .. }), "{e}");
        }
        let mut s = decode(&m, &Vector3::new(0.5, -1.0, -1.0)).unwrap();
        s.knees.swing = KneeState::Free;
        assert!(matches!(
            encode(&m, &s),
            Err(AnalysisError::OffSection { .. })
        ));
        // The knee-locked variant has no knee states to check.
        let ml = model(Variant::KneeLocked, 0.0);
        assert!(encode(&ml, &s).is_ok());
    }

    #[test]
    fn straight_legs_give_the_mirror_posture() {
        let m = model(Variant::KneeFree, 0.0);
        let (st, sw) = thigh_angles(&m, &Vector3::new(0.6, -1.0, -0.5)).unwrap();
        assert_eq!(st, 0.3);
        assert_eq!(sw, -0.3);
    }
}
