//! Where things are in a machine file: line and column of every key, and the error type
//! that names them.

use std::collections::BTreeMap;
use std::fmt;
use std::path::PathBuf;

/// A 1-based line and column in the machine file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    /// Line (1-based).
    pub line: usize,
    /// Column (1-based, in characters).
    pub column: usize,
}

/// Dotted field path → location of its key (tables of arrays indexed `spring[0]`).
#[derive(Debug, Clone, Default)]
pub struct Spans {
    map: BTreeMap<String, Location>,
}

impl Spans {
    /// Record a field.
    pub fn insert(&mut self, field: impl Into<String>, at: Location) {
        self.map.insert(field.into(), at);
    }

    /// Every recorded field and its location, sorted by field path.
    pub fn iter(&self) -> impl Iterator<Item = (&str, Location)> + '_ {
        self.map.iter().map(|(k, l)| (k.as_str(), *l))
    }

    /// Number of recorded fields.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    /// Whether nothing is recorded.
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }

    /// Location of `field`, or of its nearest recorded parent (`a.b[2].c` → `a.b[2]` → `a.b`
    /// → `a`).
    pub fn locate(&self, field: &str) -> Option<Location> {
        let mut f = field;
        loop {
            if let Some(l) = self.map.get(f) {
                return Some(*l);
            }
            let cut = f.rfind(['.', '['])?;
            f = &f[..cut];
        }
    }
}

/// A refused machine file: which file, where, which field, what is wrong and what to do.
#[derive(Debug, Clone, PartialEq)]
pub struct MachineError {
    /// The machine file.
    pub file: PathBuf,
    /// Line and column, when known.
    pub location: Option<Location>,
    /// The dotted field path, when known.
    pub field: Option<String>,
    /// What is wrong and what to do.
    pub message: String,
}

impl fmt::Display for MachineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(l) = self.location {
            write!(f, ":{}:{}", l.line, l.column)?;
        }
        if let Some(field) = &self.field {
            write!(f, ": {field}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for MachineError {}
