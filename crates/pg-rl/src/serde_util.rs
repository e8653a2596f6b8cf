//! Serde helpers (crate-private): const-generic arrays and floats that may be infinite.
//!
//! `serde` implements `Serialize`/`Deserialize` for arrays only up to length 32 and not for
//! a const-generic `[T; N]`, so array fields use [`arr`]. JSON has no infinities (serde_json
//! writes them as `null`), so bounds, whose default upper end is `+∞`, use [`ext_f64`].

/// `#[serde(with = "crate::serde_util::arr")]` for a `[T; N]` field: a JSON array of length `N`.
pub(crate) mod arr {
    use serde::de::Error as _;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub(crate) fn serialize<S, T, const N: usize>(a: &[T; N], s: S) -> Result<S::Ok, S::Error>
    where
        S: Serializer,
        T: Serialize,
    {
        s.collect_seq(a.iter())
    }

    pub(crate) fn deserialize<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
    where
        D: Deserializer<'de>,
        T: Deserialize<'de>,
    {
        let v: Vec<T> = Vec::deserialize(d)?;
        let len = v.len();
        v.try_into()
            .map_err(|_| D::Error::invalid_length(len, &ExpectedLen(N)))
    }

    struct ExpectedLen(usize);

    impl serde::de::Expected for ExpectedLen {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "an array of length {}", self.0)
        }
    }
}

/// `#[serde(default, with = "crate::serde_util::opt_arr")]` for an `Option<[T; N]>` field:
/// `null` or a JSON array of length `N`.
pub(crate) mod opt_arr {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub(crate) fn serialize<S, T, const N: usize>(
        a: &Option<[T; N]>,
        s: S,
    ) -> Result<S::Ok, S::Error>
    where
        S: Serializer,
        T: Serialize,
    {
        match a {
            Some(a) => s.collect_seq(a.iter()),
            None => s.serialize_none(),
        }
    }

    pub(crate) fn deserialize<'de, D, T, const N: usize>(d: D) -> Result<Option<[T; N]>, D::Error>
    where
        D: Deserializer<'de>,
        T: Deserialize<'de>,
    {
        Option::<Vec<T>>::deserialize(d)?
            .map(|v| {
                let len = v.len();
                v.try_into().map_err(|_| {
                    serde::de::Error::invalid_length(len, &"an array of the learner's length")
                })
            })
            .transpose()
    }
}

/// `#[serde(with = "crate::serde_util::ext_f64")]` for an `f64` that may be `±∞` or NaN:
/// finite values are JSON numbers, the others the strings `"inf"`, `"-inf"`, `"nan"`.
pub(crate) mod ext_f64 {
    use serde::de::{self, Visitor};
    use serde::{Deserializer, Serializer};

    pub(crate) fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_finite() {
            s.serialize_f64(*x)
        } else if x.is_nan() {
            s.serialize_str("nan")
        } else if *x > 0.0 {
            s.serialize_str("inf")
        } else {
            s.serialize_str("-inf")
        }
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        d.deserialize_any(ExtF64)
    }

    struct ExtF64;

    impl Visitor<'_> for ExtF64 {
        type Value = f64;

        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("a number or one of \"inf\", \"+inf\", \"-inf\", \"nan\"")
        }

        fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
            Ok(v)
        }

        #[allow(clippy::cast_precision_loss)]
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
            Ok(v as f64)
        }

        #[allow(clippy::cast_precision_loss)]
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
            Ok(v as f64)
        }

        fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
            match v {
                "inf" | "+inf" | "infinity" | "+infinity" => Ok(f64::INFINITY),
                "-inf" | "-infinity" => Ok(f64::NEG_INFINITY),
                "nan" => Ok(f64::NAN),
                _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
            }
        }
    }
}
