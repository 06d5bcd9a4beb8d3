//! Field overrides of a scenario file (`controller.kp=2e4`, `contacts[2].pad.stiffness=800`):
//! applied to the TOML before it is validated, for parameter sweeps and batch runs. The
//! scenario's own checks then judge the new values, with the override's path in the message.

use toml::{Table, Value};

use super::ScenarioError;

/// One override: a dotted TOML path, `[k]` selecting the k-th table of an array of tables
/// (0-based, as the scenario's error messages count), and the value as TOML text.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldOverride {
    /// The field, e.g. `planner.supervisor.remove_threshold` or `contacts[2].pad.stiffness`.
    pub path: String,
    /// The new value as TOML: `2e4`, `"stop"`, `[0.0, 0.1, 0.0]`.
    pub value: String,
}

impl FieldOverride {
    /// Parses `PATH=VALUE`.
    pub fn parse(text: &str, file: &str) -> Result<Self, ScenarioError> {
        match text.split_once('=') {
            Some((path, value)) if !path.trim().is_empty() && !value.trim().is_empty() => {
                Ok(Self {
                    path: path.trim().to_string(),
                    value: value.trim().to_string(),
                })
            }
            _ => Err(invalid(
                file,
                text,
                "?",
                "PATH=VALUE, e.g. controller.kp=2e4 or contacts[2].pad.stiffness=800",
            )),
        }
    }
}

impl std::fmt::Display for FieldOverride {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} = {}", self.path, self.value)
    }
}

/// The scenario text with every override applied in order (the TOML re-written; comments are
/// not kept). `file` names the scenario in errors: a path that leads nowhere, a value that is
/// not TOML.
pub fn apply_overrides(
    text: &str,
    file: &str,
    overrides: &[FieldOverride],
) -> Result<String, ScenarioError> {
    let mut doc: Table = super::syntax::parse_toml(text, file)?;
    for o in overrides {
        let value = parse_value(o, file)?;
        set(&mut doc, o, value, file)?;
    }
    toml::to_string(&doc).map_err(|e| {
        let list: Vec<String> = overrides.iter().map(ToString::to_string).collect();
        invalid(file, "overrides", &list.join(", "), &e.to_string())
    })
}

fn invalid(file: &str, field: &str, value: &str, expected: &str) -> ScenarioError {
    ScenarioError::Invalid {
        file: file.to_string(),
        field: field.to_string(),
        value: value.to_string(),
        expected: expected.to_string(),
    }
}

/// The override's value as a TOML value.
fn parse_value(o: &FieldOverride, file: &str) -> Result<Value, ScenarioError> {
    let mut wrapped: Table = toml::from_str(&format!("v = {}", o.value)).map_err(|_| {
        invalid(
            file,
            &o.path,
            &o.value,
            "a TOML value: a number (2e4), a string in quotes (\"stop\"), true/false or an array",
        )
    })?;
    wrapped
        .remove("v")
        .ok_or_else(|| invalid(file, &o.path, &o.value, "one TOML value"))
}

/// One step of a path: a key, and the array index after it if any.
fn steps(path: &str) -> Option<Vec<(&str, Option<usize>)>> {
    path.split('.')
        .map(|s| match s.split_once('[') {
            None if !s.is_empty() => Some((s, None)),
            Some((key, rest)) if !key.is_empty() => {
                let index = rest.strip_suffix(']')?.parse().ok()?;
                Some((key, Some(index)))
            }
            _ => None,
        })
        .collect()
}

/// Sets the field the override names: every table on the way must exist (the last key may
/// be new: the scenario's parser rejects unknown names with the nearest valid one).
fn set(doc: &mut Table, o: &FieldOverride, value: Value, file: &str) -> Result<(), ScenarioError> {
    let path = steps(&o.path).ok_or_else(|| {
        invalid(
            file,
            &o.path,
            &o.value,
            "a dotted path of field names, [k] after an array of tables: controller.kp, contacts[2].pad.stiffness",
        )
    })?;
    let Some(((last, last_index), parents)) = path.split_last() else {
        return Err(invalid(file, &o.path, &o.value, "a field path"));
    };
    let mut table = doc;
    let mut walked = String::new();
    for (key, index) in parents {
        walked += if walked.is_empty() { "" } else { "." };
        walked += key;
        table = match (table.get_mut(*key), index) {
            (Some(Value::Table(t)), None) => t,
            (Some(Value::Array(items)), Some(k)) => {
                let len = items.len();
                walked += &format!("[{k}]");
                match items.get_mut(*k) {
                    Some(Value::Table(t)) => t,
                    _ => {
                        return Err(invalid(
                            file,
                            &o.path,
                            &o.value,
                            &format!(
                                "an index below {len}: the scenario has {len} [[{key}]] table(s)"
                            ),
                        ))
                    }
                }
            }
            _ => {
                return Err(invalid(
                    file,
                    &o.path,
                    &o.value,
                    &format!("a path through the scenario's tables: it has no table {walked}"),
                ))
            }
        };
    }
    match last_index {
        None => {
            table.insert((*last).to_string(), value);
        }
        Some(k) => match table.get_mut(*last) {
            Some(Value::Array(items)) if *k < items.len() => items[*k] = value,
            _ => {
                return Err(invalid(
                    file,
                    &o.path,
                    &o.value,
                    &format!("an existing array element: {last} has no element {k}"),
                ))
            }
        },
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn o(path: &str, value: &str) -> FieldOverride {
        FieldOverride {
            path: path.into(),
            value: value.into(),
        }
    }

    const TEXT: &str = "name = \"x\"\n[controller]\nkp = 5e4\n[[contacts]]\nxi = [0.1, 0.0]\n[[contacts]]\nxi = [0.2, 0.0]\n";

    fn applied(overrides: &[FieldOverride]) -> Table {
        match apply_overrides(TEXT, "x.toml", overrides) {
            Ok(text) => match toml::from_str(&text) {
                Ok(t) => t,
                Err(e) => panic!("{e}: {text}"),
            },
            Err(e) => panic!("{e}"),
        }
    }

    fn error(overrides: &[FieldOverride]) -> String {
        match apply_overrides(TEXT, "x.toml", overrides) {
            Ok(text) => panic!("accepted: {text}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn overrides_set_tables_array_tables_and_array_elements() {
        let t = applied(&[
            o("controller.kp", "2e4"),
            o("contacts[1].xi[0]", "0.25"),
            o("name", "\"y\""),
        ]);
        assert_eq!(t["controller"]["kp"].as_float(), Some(2e4));
        assert_eq!(t["contacts"][1]["xi"][0].as_float(), Some(0.25));
        assert_eq!(t["contacts"][0]["xi"][0].as_float(), Some(0.1));
        assert_eq!(t["name"].as_str(), Some("y"));
    }

    #[test]
    fn bad_paths_and_values_are_named() {
        let e = error(&[o("planner.period", "1")]);
        assert!(
            e.contains("planner.period") && e.contains("no table planner"),
            "{e}"
        );
        let e = error(&[o("contacts[2].xi", "[0.0, 0.0]")]);
        assert!(e.contains("an index below 2"), "{e}");
        let e = error(&[o("controller.kp", "fast")]);
        assert!(
            e.contains("controller.kp = fast") && e.contains("a TOML value"),
            "{e}"
        );
        let e = error(&[o("contacts[x].xi", "1")]);
        assert!(e.contains("a dotted path"), "{e}");
        let e = error(&[o("contacts[0].xi[5]", "1")]);
        assert!(e.contains("xi has no element 5"), "{e}");
        assert!(FieldOverride::parse("kp", "x.toml").is_err());
        assert_eq!(
            FieldOverride::parse(" controller.kp = 2e4 ", "x.toml").ok(),
            Some(o("controller.kp", "2e4"))
        );
    }
}
