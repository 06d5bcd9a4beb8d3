//! TOML parsing with errors that give the line, the column and the nearest valid name.

use serde::de::DeserializeOwned;

use super::ScenarioError;

/// Parses TOML text into `T`, mapping parser errors to [`ScenarioError::Syntax`].
pub fn parse_toml<T: DeserializeOwned>(text: &str, file: &str) -> Result<T, ScenarioError> {
    toml::from_str(text).map_err(|e| {
        let (line, column) = e
            .span()
            .map(|s| line_column(text, s.start))
            .unwrap_or((1, 1));
        let message = e.message().trim().to_string();
        ScenarioError::Syntax {
            file: file.to_string(),
            line,
            column,
            hint: nearest_name_hint(&message),
            message,
        }
    })
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// For serde's "unknown field `x`, expected one of `a`, `b`" (or "unknown variant"), the
/// nearest expected name.
fn nearest_name_hint(message: &str) -> Option<String> {
    let rest = message
        .strip_prefix("unknown field ")
        .or_else(|| message.strip_prefix("unknown variant "))?;
    let mut names = rest.split('`').skip(1).step_by(2);
    let unknown = names.next()?;
    let best = names.min_by_key(|cand| levenshtein(unknown, cand))?;
    Some(format!("did you mean `{best}`?"))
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
    }
}
