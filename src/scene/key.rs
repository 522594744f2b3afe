//! Key paths into a scene, `materials[0].poisson`: how errors name a value and
//! how `--set` addresses one.

use std::fmt;

/// One step of a key path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Segment {
    /// A table key.
    Key(String),
    /// An array index (0-based).
    Index(usize),
}

/// A path from the top of a scene to one value.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct KeyPath(pub Vec<Segment>);

impl KeyPath {
    /// The path of a top-level key.
    pub fn root(key: &str) -> Self {
        KeyPath(vec![Segment::Key(key.to_string())])
    }

    /// This path followed by a table key.
    pub fn key(&self, key: &str) -> Self {
        let mut p = self.clone();
        p.0.push(Segment::Key(key.to_string()));
        p
    }

    /// This path followed by an array index.
    pub fn index(&self, i: usize) -> Self {
        let mut p = self.clone();
        p.0.push(Segment::Index(i));
        p
    }

    /// Whether `self` is `prefix` or lies below it.
    pub fn starts_with(&self, prefix: &KeyPath) -> bool {
        self.0.len() >= prefix.0.len() && self.0[..prefix.0.len()] == prefix.0[..]
    }

    /// Parses `a.b[2].c` (also accepted: `a.b.2.c`).
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut segments = Vec::new();
        for part in text.split('.') {
            let (name, mut rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            if name.is_empty() && segments.is_empty() {
                return Err(format!("'{text}' must start with a key name"));
            }
            if !name.is_empty() {
                segments.push(match name.parse::<usize>() {
                    Ok(i) if !segments.is_empty() => Segment::Index(i),
                    _ => Segment::Key(name.to_string()),
                });
            }
            while !rest.is_empty() {
                let close = rest
                    .find(']')
                    .ok_or_else(|| format!("'{text}': '[' without ']'"))?;
                let index = rest[1..close]
                    .parse::<usize>()
                    .map_err(|_| format!("'{text}': '{}' is not an index", &rest[1..close]))?;
                segments.push(Segment::Index(index));
                rest = &rest[close + 1..];
                if !rest.is_empty() && !rest.starts_with('[') {
                    return Err(format!("'{text}': unexpected '{rest}' after an index"));
                }
            }
        }
        if segments.is_empty() {
            return Err("an empty key path".into());
        }
        Ok(KeyPath(segments))
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Segment::Key(k) if i == 0 => write!(f, "{k}")?,
                Segment::Key(k) => write!(f, ".{k}")?,
                Segment::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_both_index_spellings() {
        let a = KeyPath::parse("materials[1].poisson").unwrap();
        let b = KeyPath::parse("materials.1.poisson").unwrap();
        assert_eq!(a, b);
        assert_eq!(a.to_string(), "materials[1].poisson");
        assert!(KeyPath::parse("a[x]").is_err());
        assert!(KeyPath::parse("").is_err());
    }
}
