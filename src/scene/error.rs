//! Scene errors: every one names the file, the line, the key, the value and
//! what is allowed, so a user can fix the scene without reading code.

use std::fmt;

use toml::de::{DeTable, DeValue};

use super::key::{KeyPath, Segment};

/// Where a bad value came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origin {
    /// A line of the scene file (1-based).
    Line(usize),
    /// A `--set` option on the command line.
    CommandLine,
    /// Nowhere in particular (a missing section, a whole-scene problem).
    Scene,
}

/// A problem with a scene, located as precisely as possible.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// The scene file as the user named it (or `example:NAME`).
    pub file: String,
    /// Line or command-line option the value came from.
    pub origin: Origin,
    /// Key path of the value, `materials[0].poisson`; empty for syntax errors.
    pub key: String,
    /// The value as written, when there is one.
    pub value: Option<String>,
    /// What is wrong and what is allowed.
    pub problem: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        match self.origin {
            Origin::Line(n) => write!(f, ":{n}")?,
            Origin::CommandLine => write!(f, " (--set)")?,
            Origin::Scene => {}
        }
        write!(f, ": ")?;
        match (&self.key.is_empty(), &self.value) {
            (false, Some(v)) => write!(f, "{} = {v}: ", self.key)?,
            (false, None) => write!(f, "{}: ", self.key)?,
            _ => {}
        }
        write!(f, "{}", self.problem)
    }
}

impl std::error::Error for SceneError {}

/// A problem found while checking or building a scene, before it is located.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    /// Key path of the offending value.
    pub key: KeyPath,
    /// The value, formatted.
    pub value: Option<String>,
    /// What is wrong and what is allowed.
    pub problem: String,
}

impl Invalid {
    /// A bad value at `key`.
    pub fn new(key: KeyPath, value: impl fmt::Display, problem: impl Into<String>) -> Self {
        Invalid {
            key,
            value: Some(value.to_string()),
            problem: problem.into(),
        }
    }

    /// A problem with `key` as a whole (missing, inconsistent).
    pub fn at(key: KeyPath, problem: impl Into<String>) -> Self {
        Invalid {
            key,
            value: None,
            problem: problem.into(),
        }
    }
}

/// Turns key paths into file lines, knowing which keys `--set` replaced.
#[derive(Debug, Clone)]
pub struct Locator {
    /// File name for messages.
    pub file: String,
    text: String,
    overridden: Vec<KeyPath>,
}

impl Locator {
    /// A locator for `text`, read from `file`, with `overridden` keys set on the command line.
    pub fn new(file: String, text: String, overridden: Vec<KeyPath>) -> Self {
        Locator {
            file,
            text,
            overridden,
        }
    }

    /// The located error for `invalid`.
    pub fn locate(&self, invalid: Invalid) -> SceneError {
        let origin = if self.overridden.iter().any(|o| invalid.key.starts_with(o)) {
            Origin::CommandLine
        } else {
            self.line_of(&invalid.key)
                .map(Origin::Line)
                .unwrap_or(Origin::Scene)
        };
        SceneError {
            file: self.file.clone(),
            origin,
            key: invalid.key.to_string(),
            value: invalid.value,
            problem: invalid.problem,
        }
    }

    /// An error of the whole file (syntax) at a byte offset.
    pub fn at_offset(&self, offset: Option<usize>, problem: String) -> SceneError {
        SceneError {
            file: self.file.clone(),
            origin: offset
                .map(|o| Origin::Line(line_at(&self.text, o)))
                .unwrap_or(Origin::Scene),
            key: String::new(),
            value: None,
            problem,
        }
    }

    /// Line of the deepest part of `key` that the file spells out.
    fn line_of(&self, key: &KeyPath) -> Option<usize> {
        let doc = DeTable::parse(&self.text).ok()?;
        let mut offset = None;
        let mut table = Some(doc.get_ref());
        let mut value: Option<&DeValue> = None;
        for seg in &key.0 {
            let next = match (seg, table, value) {
                (Segment::Key(k), Some(t), _) => t
                    .iter()
                    .find(|(name, _)| name.get_ref().as_ref() == k.as_str())
                    .map(|(name, v)| (name.span().start, v)),
                (Segment::Index(i), _, Some(DeValue::Array(a))) => {
                    a.get(*i).map(|v| (v.span().start, v))
                }
                _ => None,
            };
            let Some((start, v)) = next else { break };
            offset = Some(start);
            value = Some(v.get_ref());
            table = v.get_ref().as_table();
        }
        offset.map(|o| line_at(&self.text, o))
    }
}

/// 1-based line of byte `offset` in `text`.
fn line_at(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_lines_of_nested_keys() {
        let text = "[simulation]\ndt = 1e-6\n\n[[materials]]\nname = \"a\"\n\n[[materials]]\nname = \"b\"\npoisson = 0.6\n";
        let loc = Locator::new("s.toml".into(), text.into(), vec![]);
        let key = KeyPath::root("materials").index(1).key("poisson");
        let e = loc.locate(Invalid::new(key, 0.6, "must be below 0.5"));
        assert_eq!(e.origin, Origin::Line(9));
        assert_eq!(
            e.to_string(),
            "s.toml:9: materials[1].poisson = 0.6: must be below 0.5"
        );
        // a missing key points at the header of its table
        let missing = KeyPath::root("materials").index(0).key("density");
        assert_eq!(
            loc.locate(Invalid::at(missing, "missing")).origin,
            Origin::Line(4)
        );
    }
}
