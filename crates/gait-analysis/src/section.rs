//! The Poincaré section (documented in the crate docs, section "The Poincaré section").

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
