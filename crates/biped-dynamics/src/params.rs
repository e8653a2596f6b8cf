//! Physical parameters (documented in the crate docs, section "Physical parameters").

use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::error::ParamsError;

/// Largest parameter file read \[bytes\] (1 MiB; a card-§10 file is a few hundred bytes).
pub const MAX_PARAMS_FILE_BYTES: u64 = 1 << 20;

/// Admissible gravity g [m/s²]: from a small asteroid's to 100 g.
pub const GRAVITY_RANGE: (f64, f64) = (1e-2, 1e3);
/// Admissible |slope ε| \[rad\]: strictly below π/4 (45°), beyond which no walker of
/// this family stands.
pub const MAX_ABS_SLOPE: f64 = std::f64::consts::FRAC_PI_4;
/// Admissible segment length \[m\] (thigh, shank).
pub const LENGTH_RANGE: (f64, f64) = (1e-3, 100.0);
/// Largest mass of any body \[kg\] (hip, segment, foot); zero is allowed (massless
/// parts), negative is not.
pub const MAX_MASS: f64 = 1e6;
/// Largest segment inertia about its own centre of mass \[kg·m²\]; zero is allowed.
pub const MAX_INERTIA: f64 = 1e6;
/// Largest |knee stop| \[rad\] (a knee angle beyond ±π is not a knee).
pub const MAX_ABS_KNEE: f64 = std::f64::consts::PI;

/// A rigid rod-like link of the leg (thigh or shank).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Link {
    /// Length from the proximal to the distal joint \[m\] (**paper**: 0.33).
    pub length: f64,
    /// Mass \[kg\] (**paper**: 0.50).
    pub mass: f64,
    /// Distance of the centre of mass from the proximal joint \[m\] (**model**: mid-length).
    pub com: f64,
    /// Moment of inertia about the segment's own centre of mass \[kg·m²\]
    /// (**model**: uniform rod, m l²/12).
    pub inertia: f64,
}

impl Default for Link {
    fn default() -> Self {
        let (length, mass) = (0.33, 0.5);
        Link {
            length,
            mass,
            com: length / 2.0,
            inertia: mass * length * length / 12.0,
        }
    }
}

/// The round foot, rigid with its shank.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Foot {
    /// Radius of the circular sole \[m\] (**paper**: 0.13). Its centre lies on the shank
    /// axis, `radius` above the ankle.
    pub radius: f64,
    /// Point mass at the ankle \[kg\] (**paper**: 0.020).
    pub mass: f64,
}

impl Default for Foot {
    fn default() -> Self {
        Foot {
            radius: 0.13,
            mass: 0.02,
        }
    }
}

/// The two knee stops, as knee angles κ = φ_thigh − φ_shank \[rad\].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KneeLimits {
    /// Extension stop (**paper**: 0, the straight leg).
    pub min: f64,
    /// Flexion stop (**paper**: π/4).
    pub max: f64,
}

impl Default for KneeLimits {
    fn default() -> Self {
        KneeLimits {
            min: 0.0,
            max: std::f64::consts::FRAC_PI_4,
        }
    }
}

/// Every physical parameter of the walker, unchecked (model §10's JSON shape).
///
/// ```
/// use biped_dynamics::{ModelParams, Variant};
/// let p: ModelParams = serde_json::from_str(r#"{ "slope": 0.04 }"#).unwrap();
/// assert_eq!(p.hip_mass, 4.0); // missing fields keep the model's defaults
/// let model = p.check(Variant::KneeFree).unwrap();
/// assert_eq!(model.params().slope, 0.04);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelParams {
    /// Gravitational acceleration [m/s²] (**model**: 9.81).
    pub gravity: f64,
    /// Slope angle ε \[rad\], positive downhill in the walking direction (**paper**: 0.03).
    pub slope: f64,
    /// Point mass at the hip \[kg\] (**paper**: 4.0).
    pub hip_mass: f64,
    /// Both thighs.
    pub thigh: Link,
    /// Both shanks.
    pub shank: Link,
    /// Both feet.
    pub foot: Foot,
    /// Knee stops.
    pub knee: KneeLimits,
}

impl Default for ModelParams {
    fn default() -> Self {
        ModelParams {
            gravity: 9.81,
            slope: 0.03,
            hip_mass: 4.0,
            thigh: Link::default(),
            shank: Link::default(),
            foot: Foot::default(),
            knee: KneeLimits::default(),
        }
    }
}

/// Which joints move (model §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// Both knees rigid for the whole run: a 2-DOF round-foot compass walker (stage 1).
    KneeLocked,
    /// The hybrid system with unilateral knee stops (stage 2).
    KneeFree,
}

/// A point-foot compass walker (the special case of model §10): foot radius and mass 0,
/// a massless shank, the whole leg mass on the thigh. Named fields instead of seven
/// positional numbers; [`ModelParams::point_foot_compass`] turns it into parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointFootCompass {
    /// Leg length, hip to foot \[m\].
    pub leg_length: f64,
    /// Hip (body) point mass \[kg\].
    pub hip_mass: f64,
    /// Mass of one leg \[kg\].
    pub leg_mass: f64,
    /// Distance of the leg's centre of mass from the hip \[m\].
    pub com_from_hip: f64,
    /// Inertia of one leg about its centre of mass \[kg·m²\].
    pub leg_inertia: f64,
    /// Gravity \[m/s²\].
    pub gravity: f64,
    /// Slope ε \[rad\].
    pub slope: f64,
}

impl ModelParams {
    /// Total mass \[kg\] (model: 6.04 with the defaults).
    pub fn total_mass(&self) -> f64 {
        self.hip_mass + 2.0 * (self.thigh.mass + self.shank.mass + self.foot.mass)
    }

    /// Straight leg length L = l_t + l_s \[m\].
    pub fn leg_length(&self) -> f64 {
        self.thigh.length + self.shank.length
    }

    /// Reads a model-§10 JSON file; missing fields keep the defaults. The result is
    /// unchecked: call [`ModelParams::check`].
    ///
    /// At most [`MAX_PARAMS_FILE_BYTES`] are read: a larger file (or an endless one such
    /// as `/dev/zero`) is refused with [`ParamsError::TooLarge`] without reading it all.
    pub fn from_json_file(path: impl AsRef<Path>) -> Result<Self, ParamsError> {
        use bounded_read::LimitedReadError;
        let path = path.as_ref();
        // Pipes are refused and the size bounded by the workspace's one bounded reader.
        let bytes =
            bounded_read::read_limited(path, MAX_PARAMS_FILE_BYTES).map_err(|e| match e {
                LimitedReadError::TooLarge { limit } => ParamsError::TooLarge {
                    path: path.display().to_string(),
                    limit,
                },
                LimitedReadError::Io(e) => ParamsError::Io {
                    path: path.display().to_string(),
                    message: e.to_string(),
                },
            })?;
        let text = String::from_utf8(bytes).map_err(|e| ParamsError::Parse {
            message: format!("{}: not UTF-8 text ({e})", path.display()),
        })?;
        Self::from_json_str(&text)
    }

    /// Parses model-§10 JSON text; missing fields keep the defaults.
    ///
    /// The document and its groups (`thigh`, `shank`, `foot`, `knee`) must be JSON
    /// objects with named fields: serde would otherwise read an array such as
    /// `[9.81, 0.03, 4.0]` positionally, silently assigning numbers to whatever fields
    /// come first.
    pub fn from_json_str(text: &str) -> Result<Self, ParamsError> {
        let parse = |e: serde_json::Error| ParamsError::Parse {
            message: e.to_string(),
        };
        let value: serde_json::Value = serde_json::from_str(text).map_err(parse)?;
        require_object("(the document)", &value)?;
        if let Some(map) = value.as_object() {
            for group in ["thigh", "shank", "foot", "knee"] {
                if let Some(v) = map.get(group) {
                    require_object(group, v)?;
                }
            }
        }
        serde_json::from_value(value).map_err(parse)
    }

    /// The point-foot compass gait of model §10 described by `compass` (see
    /// [`PointFootCompass`]). Run it knee-locked.
    pub fn point_foot_compass(compass: &PointFootCompass) -> Self {
        // The thigh carries the whole leg; the shank is a massless extension so that the
        // chain keeps its shape (the model has no zero-length shank, and the foot radius
        // must be smaller than the shank).
        let shank_length = 0.5 * compass.leg_length;
        ModelParams {
            gravity: compass.gravity,
            slope: compass.slope,
            hip_mass: compass.hip_mass,
            thigh: Link {
                length: compass.leg_length - shank_length,
                mass: compass.leg_mass,
                com: compass.com_from_hip,
                inertia: compass.leg_inertia,
            },
            shank: Link {
                length: shank_length,
                mass: 0.0,
                com: 0.5 * shank_length,
                inertia: 0.0,
            },
            foot: Foot {
                radius: 0.0,
                mass: 0.0,
            },
            knee: KneeLimits::default(),
        }
    }

    /// Checks every field (finite, signs, geometry) and the mass matrix of `variant`,
    /// without consuming the parameters.
    pub fn validate(&self, variant: Variant) -> Result<(), ParamsError> {
        self.check(variant).map(|_| ())
    }

    /// Checks every value against its documented physical range (everything
    /// [`check`](Self::check) does before it builds the model and tests its mass matrix).
    pub(crate) fn validate_ranges(&self) -> Result<(), ParamsError> {
        within(
            "gravity",
            self.gravity,
            GRAVITY_RANGE,
            "0.01 ≤ gravity ≤ 1000 m/s²",
        )?;
        finite("slope", self.slope)?;
        if self.slope.abs() >= MAX_ABS_SLOPE {
            return Err(ParamsError::OutOfRange {
                field: "slope",
                value: self.slope,
                expected: "|slope| < π/4 rad",
            });
        }
        mass("hip_mass", self.hip_mass)?;
        validate_link("thigh", &self.thigh)?;
        validate_link("shank", &self.shank)?;
        non_negative("foot.radius", self.foot.radius)?;
        mass("foot.mass", self.foot.mass)?;
        if self.foot.radius >= self.shank.length {
            return Err(ParamsError::OutOfRange {
                field: "foot.radius",
                value: self.foot.radius,
                expected: "smaller than shank.length",
            });
        }
        let knee = (-MAX_ABS_KNEE, MAX_ABS_KNEE);
        within("knee.min", self.knee.min, knee, "|knee.min| ≤ π rad")?;
        within("knee.max", self.knee.max, knee, "|knee.max| ≤ π rad")?;
        if self.knee.max <= self.knee.min {
            return Err(ParamsError::OutOfRange {
                field: "knee.max",
                value: self.knee.max,
                expected: "greater than knee.min",
            });
        }
        if self.total_mass() <= 0.0 {
            return Err(ParamsError::OutOfRange {
                field: "hip_mass",
                value: self.hip_mass,
                expected: "a walker with positive total mass",
            });
        }
        Ok(())
    }
}

/// Refuses a JSON value that is not an object (names the group and what it was).
fn require_object(field: &'static str, value: &serde_json::Value) -> Result<(), ParamsError> {
    use serde_json::Value;
    let found = match value {
        Value::Object(_) => return Ok(()),
        Value::Array(_) => "an array",
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
    };
    Err(ParamsError::NotAnObject { field, found })
}

/// `value` finite and in the closed interval `range` (`expected` says so in words).
fn within(
    field: &'static str,
    value: f64,
    range: (f64, f64),
    expected: &'static str,
) -> Result<(), ParamsError> {
    finite(field, value)?;
    if value < range.0 || value > range.1 {
        return Err(ParamsError::OutOfRange {
            field,
            value,
            expected,
        });
    }
    Ok(())
}

/// A mass: finite, not negative, at most [`MAX_MASS`].
fn mass(field: &'static str, value: f64) -> Result<(), ParamsError> {
    non_negative(field, value)?;
    within(field, value, (0.0, MAX_MASS), "0 ≤ mass ≤ 1e6 kg")
}

fn finite(field: &'static str, value: f64) -> Result<(), ParamsError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ParamsError::NotFinite { field, value })
    }
}

fn non_negative(field: &'static str, value: f64) -> Result<(), ParamsError> {
    finite(field, value)?;
    if value < 0.0 {
        Err(ParamsError::Negative { field, value })
    } else {
        Ok(())
    }
}

fn positive(field: &'static str, value: f64) -> Result<(), ParamsError> {
    finite(field, value)?;
    if value <= 0.0 {
        Err(ParamsError::NonPositive { field, value })
    } else {
        Ok(())
    }
}

fn validate_link(name: &'static str, s: &Link) -> Result<(), ParamsError> {
    let (length, mass_field, com, inertia) = match name {
        "thigh" => ("thigh.length", "thigh.mass", "thigh.com", "thigh.inertia"),
        _ => ("shank.length", "shank.mass", "shank.com", "shank.inertia"),
    };
    positive(length, s.length)?;
    within(length, s.length, LENGTH_RANGE, "0.001 ≤ length ≤ 100 m")?;
    mass(mass_field, s.mass)?;
    non_negative(inertia, s.inertia)?;
    within(
        inertia,
        s.inertia,
        (0.0, MAX_INERTIA),
        "0 ≤ inertia ≤ 1e6 kg·m²",
    )?;
    finite(com, s.com)?;
    if s.com < 0.0 || s.com > s.length {
        return Err(ParamsError::OutOfRange {
            field: com,
            value: s.com,
            expected: "between 0 and the segment length",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positional_arrays_are_refused_naming_the_group() {
        let err = ModelParams::from_json_str("[9.81, 0.03, 4.0]").unwrap_err();
        assert!(
            matches!(
                err,
                ParamsError::NotAnObject {
                    found: "an array",
                    ..
                }
            ),
            "{err}"
        );
        let err = ModelParams::from_json_str(r#"{"thigh": [0.33, 0.5, 0.165, 0.01]}"#).unwrap_err();
        assert!(
            matches!(err, ParamsError::NotAnObject { field: "thigh", .. }),
            "{err}"
        );
        assert!(ModelParams::from_json_str(r#"{"foot": {"radius": 0.1}}"#).is_ok());
    }

    /// An edit of the default parameters.
    type Edit = fn(&mut ModelParams);

    #[test]
    fn non_physical_values_name_their_field_before_the_mass_matrix() {
        let cases: [(&str, Edit); 6] = [
            ("gravity", |p| p.gravity = 0.0),
            ("gravity", |p| p.gravity = 1e4),
            ("hip_mass", |p| p.hip_mass = 1e300),
            ("thigh.length", |p| p.thigh.length = 1e9),
            ("shank.inertia", |p| p.shank.inertia = 1e7),
            ("slope", |p| p.slope = 0.8),
        ];
        for (field, edit) in cases {
            let mut p = ModelParams::default();
            edit(&mut p);
            let err = p.check(Variant::KneeFree).unwrap_err();
            assert!(
                matches!(err, ParamsError::OutOfRange { field: f, .. } if f == field),
                "{field}: {err}"
            );
        }
        // The ranges admit the card's walker and the massless point-foot compass gait.
        assert!(ModelParams::default().check(Variant::KneeFree).is_ok());
        let compass = ModelParams::point_foot_compass(&PointFootCompass {
            leg_length: 1.0,
            hip_mass: 10.0,
            leg_mass: 5.0,
            com_from_hip: 0.5,
            leg_inertia: 0.0,
            gravity: 9.81,
            slope: 0.05,
        });
        assert!(compass.check(Variant::KneeLocked).is_ok());
    }

    #[cfg(unix)]
    #[test]
    fn a_named_pipe_is_refused_without_blocking() {
        let fifo = std::env::temp_dir().join(format!("qpdw-params-fifo-{}", std::process::id()));
        let _ = std::fs::remove_file(&fifo);
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success(), "mkfifo must work on a unix test machine");
        let err = ModelParams::from_json_file(&fifo).unwrap_err();
        let _ = std::fs::remove_file(&fifo);
        assert!(
            matches!(&err, ParamsError::Io { message, .. } if message.contains("named pipe")),
            "{err}"
        );
    }

    #[cfg(unix)]
    #[test]
    fn an_endless_file_is_not_read_to_the_end() {
        let err = ModelParams::from_json_file("/dev/zero").unwrap_err();
        assert!(
            matches!(err, ParamsError::TooLarge { limit, .. } if limit == MAX_PARAMS_FILE_BYTES),
            "{err}"
        );
    }
}
