//! Field overrides of a scenario file (`controller.kp=2e4`, `contacts[2].pad.stiffness=800`):
//! applied to the TOML before it is validated, for parameter sweeps and batch runs. The
//! scenario's own checks then judge the new values, with the override's path in the message.
//! The file is edited in place (`toml_edit`): its layout and comments are kept, so a message's
//! line and column still point into the file the user wrote.

use std::path::{Path, PathBuf};

use toml_edit::{ArrayOfTables, DocumentMut, Item, TableLike, Value};

use super::ScenarioError;

/// One override: a dotted TOML path, `[k]` selecting the k-th table of an array of tables
/// (0-based, as the scenario's error messages count), and the value as TOML text. A whole
/// table of an array (`planner.constraints[1]`) is set from an inline table `{ kind = ... }`,
/// and `[k]` with k the number of tables appends one.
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

impl FieldOverride {
    /// Whether this override and `other` set one field, or one sets a table (or an array)
    /// holding the other's field: of the two, the later would silently replace the earlier.
    /// Indices compare as numbers (`contacts[02]` is `contacts[2]`).
    pub fn overlaps(&self, other: &FieldOverride) -> bool {
        let (Some(a), Some(b)) = (steps(&self.path), steps(&other.path)) else {
            return false;
        };
        let n = a.len().min(b.len());
        (0..n).all(|i| {
            let ((key_a, index_a), (key_b, index_b)) = (a[i], b[i]);
            // `contacts` holds `contacts[2]`: a path may end on the array itself.
            let ends_on_array = i + 1 == n
                && ((index_a.is_none() && a.len() == n) || (index_b.is_none() && b.len() == n));
            key_a == key_b && (index_a == index_b || ends_on_array)
        })
    }

    /// The path written canonically (`contacts[02] .xi` as `contacts[2].xi`); `None` for a path
    /// that is not one.
    pub fn canonical_path(&self) -> Option<String> {
        let steps = steps(&self.path)?;
        let text: Vec<String> = steps
            .iter()
            .map(|(key, index)| match index {
                Some(k) => format!("{key}[{k}]"),
                None => (*key).to_string(),
            })
            .collect();
        Some(text.join("."))
    }

    /// Whether the field lies in a part of the scenario a plan never reads (see
    /// [`PLAN_IGNORES`]): a planner-only run would silently ignore it.
    pub fn plan_ignores(&self) -> bool {
        steps(&self.path).is_some_and(|s| {
            PLAN_IGNORES
                .iter()
                .any(|p| s.len() >= p.len() && s.iter().zip(*p).all(|((key, _), q)| key == q))
        })
    }
}

/// The fields (with every table and array index under them) the planner (39) and its
/// claims never read: the controller, the simulation and its contact-loss hazard, gravity,
/// the masses and inertias, the joints' efforts and velocity limits, pad damping and friction.
/// The plan is kinematic: it reads the robot's geometry and joint ranges, the object's shape,
/// pose and trajectory, the contacts' charts, places, pads' rest lengths and stiffnesses and
/// forces (Δl_d = f_d / k), the initial state, the planner and the planner's hazards.
pub const PLAN_IGNORES: &[&[&str]] = &[
    &["gravity"],
    &["controller"],
    &["simulation"],
    &["hazards", "contact_lost"],
    &["object", "mass"],
    &["object", "inertia"],
    &["object", "friction"],
    &["contacts", "pad", "damping"],
    &["robot", "joints", "inertia"],
    &["robot", "joints", "armature"],
    &["robot", "joints", "limits", "effort"],
    &["robot", "joints", "limits", "velocity"],
];

impl std::fmt::Display for FieldOverride {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} = {}", self.path, self.value)
    }
}

/// The scenario text with every override applied in order (the rest of the file as it was).
/// `file` names the scenario in errors: a path that leads nowhere, a value that is not one TOML
/// value, a field set twice (see [`FieldOverride::overlaps`]).
pub fn apply_overrides(
    text: &str,
    file: &str,
    overrides: &[FieldOverride],
) -> Result<String, ScenarioError> {
    for (j, later) in overrides.iter().enumerate() {
        if let Some(earlier) = overrides[..j].iter().find(|e| e.overlaps(later)) {
            return Err(invalid(
                file,
                &later.path,
                &later.value,
                &format!(
                    "each field set once: `{earlier}` sets it (or a table holding it) already, and this override would silently replace that one"
                ),
            ));
        }
    }
    let mut doc = document(text, file)?;
    for o in overrides {
        let value = parse_value(o, file)?;
        set(doc.as_table_mut(), o, value, file)?;
    }
    Ok(doc.to_string())
}

/// The file as an editable document; a malformed one gets the scenario parser's message (line,
/// column, nearest name).
fn document(text: &str, file: &str) -> Result<DocumentMut, ScenarioError> {
    super::syntax::parse_toml::<toml::Table>(text, file)?;
    text.parse()
        .map_err(|e: toml_edit::TomlError| invalid(file, "(the file)", "", &e.to_string()))
}

fn invalid(file: &str, field: &str, value: &str, expected: &str) -> ScenarioError {
    ScenarioError::Invalid {
        file: file.to_string(),
        field: field.to_string(),
        value: value.to_string(),
        expected: expected.to_string(),
    }
}

/// The override's value: exactly one TOML value.
fn parse_value(o: &FieldOverride, file: &str) -> Result<Value, ScenarioError> {
    o.value.parse::<Value>().map_err(|_| {
        invalid(
            file,
            &o.path,
            &o.value,
            "one TOML value: a number (2e4), a string in quotes (\"stop\"), true/false, an array or an inline table ({ kind = ... })",
        )
    })
}

/// One step of a path: a key, and the array index after it if any.
fn steps(path: &str) -> Option<Vec<(&str, Option<usize>)>> {
    path.split('.')
        .map(|s| match s.trim().split_once('[') {
            None if !s.trim().is_empty() => Some((s.trim(), None)),
            Some((key, rest)) if !key.trim().is_empty() => {
                let index = rest.strip_suffix(']')?.trim().parse().ok()?;
                Some((key.trim(), Some(index)))
            }
            _ => None,
        })
        .collect()
}

/// Sets the field the override names: every table on the way must exist (the last key may
/// be new: the scenario's parser rejects unknown names with the nearest valid one). A value
/// replaced keeps its spacing and trailing comment.
fn set(
    doc: &mut dyn TableLike,
    o: &FieldOverride,
    value: Value,
    file: &str,
) -> Result<(), ScenarioError> {
    let error = |expected: &str| invalid(file, &o.path, &o.value, expected);
    let path = steps(&o.path).ok_or_else(|| {
        error("a dotted path of field names, [k] after an array of tables: controller.kp, contacts[2].pad.stiffness")
    })?;
    let Some(((last, last_index), parents)) = path.split_last() else {
        return Err(error("a field path"));
    };
    let mut table = doc;
    let mut walked = String::new();
    for (key, index) in parents {
        walked += if walked.is_empty() { "" } else { "." };
        walked += key;
        let no_table = || {
            error(&format!(
                "a path through the scenario's tables: it has no table {walked}"
            ))
        };
        let item = table.get_mut(key).ok_or_else(no_table)?;
        table = match index {
            None => item.as_table_like_mut().ok_or_else(no_table)?,
            Some(k) => {
                let Some(tables) = item.as_array_of_tables_mut() else {
                    return Err(no_table());
                };
                let len = tables.len();
                match tables.get_mut(*k) {
                    Some(t) => t,
                    None => {
                        return Err(error(&format!(
                            "an index below {len}: the scenario has {len} [[{key}]] table(s)"
                        )))
                    }
                }
            }
        };
    }
    let slot: &mut Value = match (table.get_mut(last), last_index) {
        (None, None) => {
            table.insert(last, Item::Value(value));
            return Ok(());
        }
        (Some(item), None) => match item.as_value_mut() {
            Some(v) => v,
            None => {
                // A table replaced by a value: the parser says what the field must be.
                *item = Item::Value(value);
                return Ok(());
            }
        },
        (Some(item), Some(k)) => {
            if let Some(tables) = item.as_array_of_tables_mut() {
                return set_array_table(tables, *k, value, last, &error);
            }
            match item.as_array_mut().and_then(|a| a.get_mut(*k)) {
                Some(v) => v,
                None => {
                    return Err(error(&format!(
                        "an existing array element: {last} has no element {k}"
                    )))
                }
            }
        }
        (None, Some(0)) if matches!(value, Value::InlineTable(_)) => {
            let mut tables = ArrayOfTables::new();
            set_array_table(&mut tables, 0, value, last, &error)?;
            table.insert(last, Item::ArrayOfTables(tables));
            return Ok(());
        }
        (None, Some(k)) => {
            return Err(error(&format!(
                "an existing array element: {last} has no element {k}"
            )))
        }
    };
    let decor = slot.decor().clone();
    *slot = value;
    *slot.decor_mut() = decor;
    Ok(())
}

/// Table `k` of the array of tables `[[last]]` replaced by the inline table `value`, or a
/// table appended when k is their number.
fn set_array_table(
    tables: &mut ArrayOfTables,
    k: usize,
    value: Value,
    last: &str,
    error: &dyn Fn(&str) -> ScenarioError,
) -> Result<(), ScenarioError> {
    let Value::InlineTable(inline) = value else {
        return Err(error(&format!(
            "an inline table {{ ... }}: {last}[{k}] is a [[{last}]] table"
        )));
    };
    let len = tables.len();
    let table = inline.into_table();
    match tables.get_mut(k) {
        Some(t) => *t = table,
        None if k == len => tables.push(table),
        None => {
            return Err(error(&format!(
                "an index up to {len}: the scenario has {len} [[{last}]] table(s), and [{len}] appends one"
            )))
        }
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

    fn applied(overrides: &[FieldOverride]) -> toml::Table {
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
    fn a_whole_array_table_is_replaced_or_appended() {
        let t = applied(&[
            o("contacts[1]", "{ xi = [0.5, 0.0], finger = \"b\" }"),
            o("contacts[2]", "{ xi = [0.7, 0.0] }"),
        ]);
        let contacts = t["contacts"].as_array().map(Vec::len);
        assert_eq!(contacts, Some(3));
        assert_eq!(t["contacts"][1]["xi"][0].as_float(), Some(0.5));
        assert_eq!(t["contacts"][1]["finger"].as_str(), Some("b"));
        assert_eq!(t["contacts"][2]["xi"][0].as_float(), Some(0.7));
        assert_eq!(t["contacts"][0]["xi"][0].as_float(), Some(0.1));
        // The first table of an array the file does not have yet.
        let t = applied(&[o("extras[0]", "{ a = 1.0 }")]);
        assert_eq!(t["extras"][0]["a"].as_float(), Some(1.0));
        let e = error(&[o("extras[1]", "{ a = 1.0 }")]);
        assert!(e.contains("extras has no element 1"), "{e}");
        let e = error(&[o("contacts[3]", "{ xi = [0.7, 0.0] }")]);
        assert!(
            e.contains("an index up to 2") && e.contains("[2] appends one"),
            "{e}"
        );
        let e = error(&[o("contacts[1]", "0.5")]);
        assert!(e.contains("an inline table"), "{e}");
    }

    #[test]
    fn a_field_set_twice_or_with_its_table_is_refused() {
        for (a, b) in [
            ("controller.kp", "controller.kp"),
            ("controller.kp", "controller"),
            ("contacts[02].xi", "contacts[2]"),
            ("contacts", "contacts[1].xi[0]"),
            ("contacts[1].xi", "contacts[1].xi[0]"),
        ] {
            assert!(o(a, "1").overlaps(&o(b, "1")), "{a} / {b}");
            assert!(o(b, "1").overlaps(&o(a, "1")), "{b} / {a}");
        }
        for (a, b) in [
            ("controller.kp", "controller.kd"),
            ("contacts[0].xi", "contacts[1].xi"),
            ("contacts[1].xi[0]", "contacts[1].xi[1]"),
            ("controller.kp", "contacts[x]"),
        ] {
            assert!(!o(a, "1").overlaps(&o(b, "1")), "{a} / {b}");
        }
        let e = error(&[o("controller.kp", "2e4"), o("controller", "{ kp = 3e4 }")]);
        assert!(
            e.contains("controller = { kp = 3e4 } is invalid")
                && e.contains("`controller.kp = 2e4` sets it"),
            "{e}"
        );
    }

    #[test]
    fn plan_ignored_fields_are_the_dynamic_ones() {
        for path in [
            "controller.kp",
            "controller",
            "simulation.step",
            "gravity",
            "gravity[2]",
            "object.mass",
            "contacts[3].pad.damping",
            "robot.joints[4].inertia.mass",
        ] {
            assert!(o(path, "1").plan_ignores(), "{path}");
        }
        for path in [
            "planner.duration",
            "object",
            "object.shape.half_extents",
            "contacts[3].pad",
            "contacts[3].pad.stiffness",
            "robot.joints[4].origin.xyz",
            "hazards.singular_step",
        ] {
            assert!(!o(path, "1").plan_ignores(), "{path}");
        }
        assert_eq!(
            o(" contacts[02] . xi", "1").canonical_path().as_deref(),
            Some("contacts[2].xi")
        );
    }

    #[test]
    fn the_rest_of_the_file_keeps_its_lines_and_comments() {
        let text = "# head\n[controller]\nkp = 5e4 # the gain\nkd = 15.0\n";
        let out = match apply_overrides(text, "x.toml", &[o("controller.kp", "2e4")]) {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(
            out,
            "# head\n[controller]\nkp = 2e4 # the gain\nkd = 15.0\n"
        );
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
            e.contains("controller.kp = fast") && e.contains("one TOML value"),
            "{e}"
        );
        // Anything after the value is refused, not silently added.
        let e = error(&[o("controller.kp", "1\n[foo]\nbar = 1")]);
        assert!(e.contains("one TOML value"), "{e}");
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

/// A scenario written as another with some fields changed: the file holds only
/// `base = "other.toml"` (relative to its own folder) and an `[overrides]` table whose keys are
/// field paths as [`FieldOverride`] takes them, in quotes, e.g.
/// `"contacts[0].force_schedule" = [[4.0, 2.0], [5.0, 0.0]]`. The base may itself have a base.
#[derive(Debug, Clone, PartialEq)]
pub struct Layered {
    /// The base file's path, as the file names it joined to the file's folder.
    pub base_path: PathBuf,
    /// The base file's folder (its relative paths resolve from there).
    pub base_dir: PathBuf,
    /// The base file's text.
    pub base_text: String,
    /// The overrides, in the file's order.
    pub overrides: Vec<FieldOverride>,
}

impl Layered {
    /// `None` for a file without `base`; otherwise the base read and the overrides listed.
    /// `dir` is the file's folder, `file` names it in errors.
    pub fn parse(text: &str, file: &str, dir: &Path) -> Result<Option<Self>, ScenarioError> {
        let doc = document(text, file)?;
        let Some(base) = doc.get("base") else {
            return Ok(None);
        };
        let Some(base) = base.as_str() else {
            return Err(invalid(
                file,
                "base",
                base.to_string().trim(),
                "the base scenario's path in quotes, relative to this file: base = \"paper.toml\"",
            ));
        };
        for (key, _) in doc.iter() {
            if key != "base" && key != "overrides" {
                return Err(invalid(
                    file,
                    key,
                    "(a field beside base)",
                    &format!(
                        "only base and [overrides] in a file with a base: write it as \"{key}\" = ... in [overrides]"
                    ),
                ));
            }
        }
        let overrides = match doc.get("overrides") {
            Some(table) => listed_overrides(table, file)?,
            None => Vec::new(),
        };
        let base_path = dir.join(base);
        let io_error = |message: String| ScenarioError::Io {
            file: format!("{} (the base of {file})", base_path.display()),
            message,
        };
        let base_text = crate::input::read_text(&base_path).map_err(io_error)?;
        Ok(Some(Self {
            base_dir: base_path.parent().unwrap_or(Path::new(".")).to_path_buf(),
            base_path,
            base_text,
            overrides,
        }))
    }
}

/// The `[overrides]` table of a layered file as overrides, in the file's order.
fn listed_overrides(table: &Item, file: &str) -> Result<Vec<FieldOverride>, ScenarioError> {
    let mut overrides = Vec::new();
    let Some(table) = table.as_table_like() else {
        return Err(invalid(
            file,
            "overrides",
            table.to_string().trim(),
            "a table of \"field.path\" = value",
        ));
    };
    for (path, item) in table.iter() {
        let Some(value) = item.as_value() else {
            return Err(invalid(
                file,
                &format!("overrides.{path}"),
                "(a table)",
                "one value per field, its whole path in quotes: \"planner.supervisor.transition_rate\" = 20.0",
            ));
        };
        overrides.push(FieldOverride {
            path: path.to_string(),
            value: value.clone().decorated("", "").to_string(),
        });
    }
    Ok(overrides)
}
