//! The duplicate-key JSON reader: user JSON is refused when an object repeats a key,
//! which serde_json would otherwise resolve silently to the last value.

use std::path::Path;

use super::error::{IoError, io_err};
use super::read::read_bytes_limited;

/// Checks that no JSON object of `text` has the same key twice: serde_json keeps the
/// last value of a repeated key without a word (in structs and in its `Value` alike),
/// so `{"hip_mass": 1e300, "hip_mass": 4}` would be read as 4. A visitor walks the
/// document and refuses the first repeated key, naming it (cut to 80 characters) with
/// its line and column; any other JSON error is serde_json's own. Nesting is bounded by
/// serde_json's recursion limit (128).
pub fn validate_unique_keys(text: &str) -> Result<(), serde_json::Error> {
    use serde::Deserialize;
    let mut de = serde_json::Deserializer::from_str(text);
    UniqueKeys::deserialize(&mut de)?;
    de.end()
}

/// Reads a JSON document of at most `limit` bytes ([`read_bytes_limited`]: no pipe,
/// no endless file) as UTF-8 text with no repeated key ([`validate_unique_keys`]); every
/// error names `path`.
pub fn read_json_text(path: impl AsRef<Path>, limit: u64) -> Result<String, IoError> {
    let path = path.as_ref();
    let bytes = read_bytes_limited(path, limit)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        io_err(
            path,
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("not UTF-8 text ({e})"),
            ),
        )
    })?;
    validate_unique_keys(&text).map_err(|source| IoError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(text)
}

/// Any JSON value, checked for repeated keys on the way (see [`validate_unique_keys`]).
struct UniqueKeys;

impl<'de> serde::Deserialize<'de> for UniqueKeys {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(UniqueKeys)
    }
}

impl<'de> serde::de::Visitor<'de> for UniqueKeys {
    type Value = UniqueKeys;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Self, A::Error> {
        let mut seen = std::collections::HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if seen.contains(&key) {
                let shown: String = key.chars().take(80).collect();
                let cut = if shown.len() < key.len() { "…" } else { "" };
                return Err(serde::de::Error::custom(format!(
                    "duplicate key `{}{cut}`",
                    shown.escape_debug()
                )));
            }
            map.next_value::<UniqueKeys>()?;
            seen.insert(key);
        }
        Ok(UniqueKeys)
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self, A::Error> {
        while seq.next_element::<UniqueKeys>()?.is_some() {}
        Ok(UniqueKeys)
    }

    fn visit_bool<E>(self, _: bool) -> Result<Self, E> {
        Ok(UniqueKeys)
    }

    fn visit_i64<E>(self, _: i64) -> Result<Self, E> {
        Ok(UniqueKeys)
    }

    fn visit_u64<E>(self, _: u64) -> Result<Self, E> {
        Ok(UniqueKeys)
    }

    fn visit_f64<E>(self, _: f64) -> Result<Self, E> {
        Ok(UniqueKeys)
    }

    fn visit_str<E>(self, _: &str) -> Result<Self, E> {
        Ok(UniqueKeys)
    }

    fn visit_unit<E>(self) -> Result<Self, E> {
        Ok(UniqueKeys)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeated_keys_are_refused_at_any_depth() {
        assert!(validate_unique_keys(r#"{"a": 1, "b": {"a": [1, {"a": 2}]}}"#).is_ok());
        let e = validate_unique_keys(r#"{"hip_mass": 1e300, "hip_mass": 4}"#).unwrap_err();
        assert!(e.to_string().contains("duplicate key `hip_mass`"), "{e}");
        assert_eq!((e.line(), e.column() > 0), (1, true));
        let e = validate_unique_keys(r#"[{"t": {"x": 1, "x": 2}}]"#).unwrap_err();
        assert!(e.to_string().contains("`x`"), "{e}");
        let long = format!(r#"{{"{k}": 1, "{k}": 2}}"#, k = "k".repeat(1000));
        let e = validate_unique_keys(&long).unwrap_err().to_string();
        assert!(e.len() < 200 && e.contains('…'), "{e}");
        assert!(validate_unique_keys("{} x").is_err(), "trailing text");
        assert!(
            validate_unique_keys(&"[".repeat(200)).is_err(),
            "nesting is bounded"
        );
    }
}
