//! TOML parsing with errors that give the line, the column, the TOML path of the field and the
//! nearest valid name.

use serde::de::DeserializeOwned;
use toml::de::{DeTable, DeValue};

use super::ScenarioError;

/// Parses TOML text into `T`, mapping parser errors to [`ScenarioError::Syntax`].
pub fn parse_toml<T: DeserializeOwned>(text: &str, file: &str) -> Result<T, ScenarioError> {
    if text.trim().is_empty() {
        return Err(ScenarioError::Syntax {
            file: file.to_string(),
            line: 1,
            column: 1,
            message: "the file is empty".to_string(),
            hint: Some(
                "a scenario needs at least `name`, `motion_space`, [robot], [object], \
                 [[contacts]] and [initial]; start from scenarios/paper.toml"
                    .to_string(),
            ),
        });
    }
    toml::from_str(text).map_err(|e| {
        let mut offset = e.span().map(|s| s.start);
        let mut path = offset.and_then(|o| toml_path(text, o));
        if let Some((p, o)) = offset.and_then(|o| in_array_of_tables(text, o, e.message())) {
            (path, offset) = (Some(p), Some(o));
        }
        let (line, column) = offset.map_or((1, 1), |o| line_column(text, o));
        let message = match &path {
            Some(p) => format!("{p}: {}", e.message().trim()),
            None => e.message().trim().to_string(),
        };
        ScenarioError::Syntax {
            file: file.to_string(),
            line,
            column,
            hint: nearest_name_hint(&message)
                .or_else(|| missing_field_hint(&message, path.as_deref())),
            message,
        }
    })
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// The TOML path (`contacts[0].pad.stiffness`) of the innermost key or value whose source
/// span contains `offset`; `None` when the text does not parse as TOML or the offset lies
/// outside every key and value (e.g. a missing field of the root table).
fn toml_path(text: &str, offset: usize) -> Option<String> {
    let doc = DeTable::parse(text).ok()?;
    path_in_table(doc.get_ref(), offset, "")
}

// A table written with a `[header]` spans only its header, its keys lie elsewhere: so every
// child is searched, the deepest match winning.
fn path_in_table(table: &DeTable<'_>, offset: usize, path: &str) -> Option<String> {
    table.iter().find_map(|(key, value)| {
        let here = if path.is_empty() {
            key.get_ref().to_string()
        } else {
            format!("{path}.{}", key.get_ref())
        };
        path_in_value(value.get_ref(), offset, &here).or_else(|| {
            (key.span().contains(&offset) || value.span().contains(&offset)).then_some(here)
        })
    })
}

fn path_in_value(value: &DeValue<'_>, offset: usize, path: &str) -> Option<String> {
    match value {
        DeValue::Table(t) => path_in_table(t, offset, path),
        DeValue::Array(items) => items.iter().enumerate().find_map(|(k, item)| {
            let here = format!("{path}[{k}]");
            path_in_value(item.get_ref(), offset, &here)
                .or_else(|| item.span().contains(&offset).then_some(here))
        }),
        _ => None,
    }
}

/// An error that toml places on an array of tables' first header: serde reads a table of an
/// internally tagged enum (`[[planner.tasks]]` with its `kind`) from a buffer, so the error
/// carries the whole array's span, which is its first table's. For an unknown field, the
/// path and offset of that key in whichever table has it; otherwise the array's path (not
/// its first table's, which may be the wrong one).
fn in_array_of_tables(text: &str, offset: usize, message: &str) -> Option<(String, usize)> {
    let doc = DeTable::parse(text).ok()?;
    let (path, items) = array_at(doc.get_ref(), offset, "")?;
    let unknown = message
        .split("unknown field `")
        .nth(1)
        .and_then(|r| r.split('`').next());
    let key = unknown.and_then(|name| {
        items
            .iter()
            .enumerate()
            .find_map(|(k, item)| match item.get_ref() {
                DeValue::Table(t) => t
                    .iter()
                    .find(|(key, _)| key.get_ref() == name)
                    .map(|(key, _)| (format!("{path}[{k}].{name}"), key.span().start)),
                _ => None,
            })
    });
    Some(key.unwrap_or((path, offset)))
}

/// The array of tables (path and items) whose value starts at `offset`, if any.
fn array_at<'a>(
    table: &'a DeTable<'a>,
    offset: usize,
    path: &str,
) -> Option<(String, &'a [toml::Spanned<DeValue<'a>>])> {
    table.iter().find_map(|(key, value)| {
        let here = if path.is_empty() {
            key.get_ref().to_string()
        } else {
            format!("{path}.{}", key.get_ref())
        };
        match value.get_ref() {
            DeValue::Table(t) => array_at(t, offset, &here),
            DeValue::Array(items)
                if value.span().start == offset
                    && items
                        .iter()
                        .all(|i| matches!(i.get_ref(), DeValue::Table(_))) =>
            {
                Some((here, &items[..]))
            }
            _ => None,
        }
    })
}

/// For serde's "unknown field `x`, expected one of `a`, `b`" (or "unknown variant"), the
/// nearest expected name.
fn nearest_name_hint(message: &str) -> Option<String> {
    let at = message
        .find("unknown field ")
        .or_else(|| message.find("unknown variant "))?;
    let rest = &message[at..];
    let mut names = rest.split('`').skip(1).step_by(2);
    let unknown = names.next()?;
    let best = names.min_by_key(|cand| levenshtein(unknown, cand))?;
    Some(format!("did you mean `{best}`?"))
}

/// For serde's "missing field `x`", how to add it: to the table at `path`, or to the file.
fn missing_field_hint(message: &str, path: Option<&str>) -> Option<String> {
    let at = message.find("missing field `")?;
    let name = message[at..].split('`').nth(1)?;
    let place = path.map_or("the file".to_string(), |p| format!("`{p}`"));
    Some(format!(
        "add `{name}` to {place}; scenarios/paper.toml shows every field"
    ))
}

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_the_nearest_field() {
        let m = "unknown field `stifness`, expected one of `rest_length`, `stiffness`, `damping`";
        assert_eq!(
            nearest_name_hint(m).as_deref(),
            Some("did you mean `stiffness`?")
        );
        assert_eq!(levenshtein("kitten", "sitting"), 3);
        assert_eq!(nearest_name_hint("missing field `x`"), None);
    }

    #[test]
    fn line_and_column_are_one_based() {
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
        assert_eq!(line_column("ab", 0), (1, 1));
        // An offset inside a multi-byte character does not panic.
        assert_eq!(line_column("é", 1), (1, 1));
    }

    #[test]
    fn finds_the_toml_path_of_an_offset() {
        let text = "a = 1\n[[c]]\nx = { y = 2 }\n[[c]]\nx = { y = 3, z = [1, 2] }\n[p.q]\nr = 4\n";
        let at = |s: &str| text.rfind(s).unwrap_or(0);
        assert_eq!(toml_path(text, at("1\n")).as_deref(), Some("a"));
        assert_eq!(toml_path(text, at("3")).as_deref(), Some("c[1].x.y"));
        assert_eq!(toml_path(text, at("2]")).as_deref(), Some("c[1].x.z[1]"));
        assert_eq!(toml_path(text, at("4")).as_deref(), Some("p.q.r"));
        assert_eq!(toml_path(text, at("[p.q]")).as_deref(), Some("p.q"));
        assert_eq!(toml_path("a = [", 0), None);
    }

    #[test]
    fn names_the_table_of_a_tagged_array_that_has_the_unknown_field() {
        #[derive(serde::Deserialize, Debug)]
        #[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
        enum Task {
            A {
                #[allow(dead_code)]
                x: f64,
            },
            B {},
        }
        #[derive(serde::Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        struct File {
            #[allow(dead_code)]
            z: f64,
            #[allow(dead_code)]
            tasks: Vec<Task>,
        }
        let text = "z = 1\n[[tasks]]\nkind = \"a\"\nx = 1\n[[tasks]]\nkind = \"b\"\nbogus = 2\n";
        let Err(ScenarioError::Syntax { line, message, .. }) = parse_toml::<File>(text, "f") else {
            panic!("expected a syntax error")
        };
        assert_eq!(
            (line, message.split(':').next()),
            (7, Some("tasks[1].bogus"))
        );
        // Another error inside the buffered table names the array, not its first table.
        let text = "z = 1\n[[tasks]]\nkind = \"b\"\n[[tasks]]\nkind = \"a\"\nx = \"s\"\n";
        let Err(ScenarioError::Syntax { message, .. }) = parse_toml::<File>(text, "f") else {
            panic!("expected a syntax error")
        };
        assert!(message.starts_with("tasks: "), "{message}");
    }
}
