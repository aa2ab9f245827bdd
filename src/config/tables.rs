//! A config from tables built in code (the Python package's `redres.Config`), through the
//! same parse and validation as a file; the tables and their keys.

use super::cfg;
use super::raw::{
    RawCandidates, RawCoarseToFine, RawConfig, RawConstraints, RawDp, RawOnline, RawOutput, RawQp,
    RawResolver, RawTrajectory, RawVelocity, RawWeights,
};
use super::robot::RobotSpec;
use crate::error::{Error, Result};
use serde::de::{self, Deserialize, Deserializer, Visitor};

impl RawConfig {
    /// A config from its tables (`{"trajectory": {"kind": …}, "weights": {…}}`): written as
    /// TOML text and [parsed](Self::parse), so that it is read and checked by the same code
    /// and its errors name the same keys; without a line (there is no file to point into).
    ///
    /// ```
    /// use redres::config::RawConfig;
    /// let mut t: toml::Table = toml::from_str(
    ///     "[trajectory]\nkind = 'linear'\nwaypoints = [[30, 20, 10, 0, 0.6, 0.4], [30, 10, 10, 0.6, 0.4, 1.2]]",
    /// )
    /// .unwrap();
    /// assert_eq!(RawConfig::from_table(t.clone()).unwrap().validate().unwrap().samples, 1001);
    /// t.insert("weights".into(), toml::from_str("trvel = 1.0").unwrap());
    /// let e = RawConfig::from_table(t).unwrap_err().to_string();
    /// assert!(e.starts_with("config weights.trvel: unknown field `trvel`"), "{e}");
    /// ```
    pub fn from_table(table: toml::Table) -> Result<Self> {
        let text = toml::to_string(&table).map_err(|e| Error::Config {
            file: None,
            line: None,
            key: "<tables>".into(),
            reason: e.to_string(),
        })?;
        let mut raw = Self::parse(&text).map_err(without_line)?;
        raw.text = None;
        Ok(raw)
    }

    /// A config from settings in any order, each a table (`("weights", {travel = 0.01})`)
    /// or a key of one by its name alone (`("travel", 0.01)`: no key name is in two
    /// tables, [`table_of_key`]), then [`Self::from_table`]. A name that is neither, a key
    /// given twice (by its table and by its name) or a table given twice is an error
    /// naming it.
    ///
    /// ```
    /// use redres::config::RawConfig;
    /// use toml::Value;
    /// let s = |k: &str, v: Value| (k.to_string(), v);
    /// let weights: toml::Table = toml::from_str("travel = 0.5").unwrap();
    /// let raw = RawConfig::from_settings([s("weights", Value::Table(weights.clone())), s("count", Value::Integer(360))]).unwrap();
    /// assert_eq!((raw.weights.travel, raw.candidates.count), (Some(0.5), Some(360)));
    /// let e = RawConfig::from_settings([s("weights", Value::Table(weights)), s("travel", Value::Float(1.0))]);
    /// assert_eq!(e.unwrap_err().to_string(), "config weights.travel: given twice");
    /// let e = RawConfig::from_settings([s("trvel", Value::Float(1.0))]).unwrap_err().to_string();
    /// assert!(e.starts_with("config trvel: unknown setting: not a table (robot, trajectory, "), "{e}");
    /// ```
    pub fn from_settings(
        settings: impl IntoIterator<Item = (String, toml::Value)>,
    ) -> Result<Self> {
        let all = tables();
        let mut root = toml::Table::new();
        let mut whole: Vec<String> = Vec::new();
        for (name, value) in settings {
            // `[[obstacles]]` is an array of tables: given whole, as a list of them.
            if name == "obstacles" && value.is_array() {
                if root.insert(name.clone(), value).is_some() {
                    return Err(cfg(name, "given twice"));
                }
                continue;
            }
            let entries = if all.iter().any(|(t, _)| *t == name) {
                if whole.contains(&name) {
                    return Err(cfg(name, "given twice"));
                }
                whole.push(name.clone());
                let toml::Value::Table(t) = value else {
                    return Err(cfg(
                        name,
                        format!(
                            "a table is a table (dict) of its keys, got a {}",
                            value.type_str()
                        ),
                    ));
                };
                t.into_iter().map(|(k, v)| (name.clone(), k, v)).collect()
            } else if let Some(table) = table_of_key(&name) {
                vec![(table.to_string(), name, value)]
            } else {
                let names: Vec<&str> = all.iter().map(|(t, _)| *t).collect();
                return Err(cfg(
                    name,
                    format!(
                        "unknown setting: not a table ({}) nor a key of one",
                        names.join(", ")
                    ),
                ));
            };
            for (table, key, v) in entries {
                let t = root
                    .entry(table.clone())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                if let toml::Value::Table(t) = t {
                    if t.insert(key.clone(), v).is_some() {
                        return Err(cfg(format!("{table}.{key}"), "given twice"));
                    }
                }
            }
        }
        Self::from_table(root)
    }
}

/// `e` without its line (of a text the caller never saw).
fn without_line(e: Error) -> Error {
    match e {
        Error::Config {
            file, key, reason, ..
        } => Error::Config {
            file,
            line: None,
            key,
            reason,
        },
        Error::Setting {
            file,
            key,
            value,
            expected,
            ..
        } => Error::Setting {
            file,
            line: None,
            key,
            value,
            expected,
        },
        other => other,
    }
}

/// The field names serde reads for the struct `T`, from its derived `Deserialize` itself
/// (which hands them to `deserialize_struct`), so that they cannot drift from the tables.
fn fields_of<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
    struct Probe<'a>(&'a mut &'static [&'static str]);
    impl<'de> Deserializer<'de> for Probe<'_> {
        type Error = de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(
            self,
            _: V,
        ) -> std::result::Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> std::result::Result<V::Value, Self::Error> {
            *self.0 = fields;
            Err(de::Error::custom("probed"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    let _ = T::deserialize(Probe(&mut fields));
    fields
}

/// Every table of a config with its keys, in file order (`[robot]` first).
///
/// ```
/// let tables = redres::config::tables();
/// assert_eq!(tables[0].0, "robot");
/// assert!(tables.iter().any(|(t, keys)| *t == "weights" && keys.contains(&"travel")));
/// ```
#[must_use]
pub fn tables() -> Vec<(&'static str, &'static [&'static str])> {
    vec![
        ("robot", fields_of::<RobotSpec>()),
        ("trajectory", fields_of::<RawTrajectory>()),
        ("candidates", fields_of::<RawCandidates>()),
        ("weights", fields_of::<RawWeights>()),
        ("resolver", fields_of::<RawResolver>()),
        ("velocity", fields_of::<RawVelocity>()),
        ("online", fields_of::<RawOnline>()),
        ("coarse_to_fine", fields_of::<RawCoarseToFine>()),
        ("constraints", fields_of::<RawConstraints>()),
        ("dp", fields_of::<RawDp>()),
        ("qp", fields_of::<RawQp>()),
        ("output", fields_of::<RawOutput>()),
        ("obstacles", fields_of::<super::collision::RawObstacle>()),
        ("collision", fields_of::<super::collision::RawCollision>()),
    ]
}

/// The table holding `key` (every key name is in one table only): `"travel"` →
/// `Some("weights")`. Lets a caller give settings by their key alone.
///
/// ```
/// use redres::config::table_of_key;
/// assert_eq!(table_of_key("travel"), Some("weights"));
/// assert_eq!(table_of_key("method"), Some("resolver"));
/// assert_eq!(table_of_key("colour"), None);
/// ```
#[must_use]
pub fn table_of_key(key: &str) -> Option<&'static str> {
    tables()
        .into_iter()
        .find(|(_, keys)| keys.contains(&key))
        .map(|(t, _)| t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tables_are_the_config_s_and_no_key_is_in_two() {
        let names: Vec<&str> = tables().iter().map(|(t, _)| *t).collect();
        assert_eq!(names, fields_of::<RawConfig>());
        let mut keys: Vec<&str> = tables()
            .iter()
            .flat_map(|(_, k)| k.iter().copied())
            .collect();
        let n = keys.len();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), n, "a key name is in two tables");
        assert!(keys.contains(&"geometry") && keys.contains(&"horizon"));
    }
}
