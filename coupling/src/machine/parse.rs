//! Reading a machine file: TOML syntax (with spans), the raw serde layer, then the resolve
//! layer. Every key's line and column is recorded in [`Spans`]; every error names the file,
//! the field, its line and column and what to do.

use std::ops::Range;
use std::path::Path;

use toml::de::{DeTable, DeValue};

use super::location::{Location, MachineError, Spans};
use super::raw::RawMachine;
use super::resolve::Cx;
use super::spec::Machine;

impl Machine {
    /// Parse and validate a machine file's text; `path` names the file in messages, and
    /// relative paths in it (`cabinet.mesh`, `cabinet.reduced_body`) are resolved against
    /// its folder. No file is read.
    ///
    /// # Errors
    /// [`MachineError`] naming the field, its line and column and what to do: TOML syntax,
    /// unknown keys (with the allowed ones and the closest), wrong types, missing keys,
    /// units of the wrong dimension, values out of range, names that do not exist.
    pub fn from_toml(text: &str, path: &Path) -> Result<Machine, MachineError> {
        Machine::from_toml_enabling(text, path, &[])
    }

    /// As [`Machine::from_toml`], but the tables `[analyses.NAME]` named in `tables`
    /// (`"modes"`, `"frf"`, `"transient"`, `"hot_spots"`, `"design_study"`, `"doe"`,
    /// `"optimisation"`) that the file gives are resolved as if they said `enabled = true`,
    /// so `couple run --only doe` runs the file's own `[analyses.doe]` settings even when
    /// the table is switched off for the default run. A table the file leaves out stays
    /// at its documented default (for the studies: absent, `None`); other names have no
    /// effect.
    ///
    /// # Errors
    /// As [`Machine::from_toml`].
    pub fn from_toml_enabling(
        text: &str,
        path: &Path,
        tables: &[&str],
    ) -> Result<Machine, MachineError> {
        let lines = LineIndex::new(text);
        let syntax = |e: toml::de::Error| {
            // the recoverable parse keeps what it could read: find the field from it
            let (partial, _) = DeTable::parse_recoverable(text);
            let mut entries = Vec::new();
            walk_table(partial.get_ref(), "", &mut entries);
            let field = e
                .span()
                .and_then(|s| entry_at(&entries, s.start))
                .map(|en| en.path.clone());
            MachineError {
                file: path.to_path_buf(),
                location: e.span().map(|s| lines.location(s.start)),
                field,
                message: format!(
                    "TOML syntax error: {}; fix the syntax here (TOML: key = value, [table], [[array of tables]])",
                    e.message().trim()
                ),
            }
        };
        let table = DeTable::parse(text).map_err(syntax)?;
        let mut entries = Vec::new();
        walk_table(table.get_ref(), "", &mut entries);
        let mut spans = Spans::default();
        for e in &entries {
            spans.insert(e.path.clone(), lines.location(e.key.start));
        }
        let raw: RawMachine = serde::Deserialize::deserialize(toml::de::Deserializer::from(table))
            .map_err(|e| serde_error(&e, path, &lines, &entries))?;
        let cx = Cx {
            file: path,
            spans: &spans,
            force_enabled: tables,
        };
        let folder = path.parent().unwrap_or(Path::new(""));
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("machine");
        cx.machine(raw, folder, stem, spans.clone())
    }

    /// Read and parse a machine file (see [`Machine::from_toml`]).
    ///
    /// # Errors
    /// [`MachineError`] also when the file cannot be read.
    pub fn load(path: &Path) -> Result<Machine, MachineError> {
        Machine::load_enabling(path, &[])
    }

    /// Read and parse a machine file with some analysis tables forced on (see
    /// [`Machine::from_toml_enabling`]).
    ///
    /// # Errors
    /// [`MachineError`] also when the file cannot be read.
    pub fn load_enabling(path: &Path, tables: &[&str]) -> Result<Machine, MachineError> {
        let text = std::fs::read_to_string(path).map_err(|e| MachineError {
            file: path.to_path_buf(),
            location: None,
            field: None,
            message: format!("cannot read the machine file: {e}"),
        })?;
        Machine::from_toml_enabling(&text, path, tables)
    }
}

/// Byte offset → 1-based line and column (in characters).
struct LineIndex<'a> {
    text: &'a str,
    starts: Vec<usize>,
}

impl<'a> LineIndex<'a> {
    fn new(text: &'a str) -> Self {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        LineIndex { text, starts }
    }
    fn location(&self, byte: usize) -> Location {
        let byte = byte.min(self.text.len());
        let line = self.starts.partition_point(|&s| s <= byte);
        let start = self.starts[line - 1];
        let column = self
            .text
            .get(start..byte)
            .map_or(byte - start, |s| s.chars().count())
            + 1;
        Location { line, column }
    }
}

/// One key (or array element) of the document: its dotted path, the span of its key (of the
/// element, or the `[[header]]`, for array elements) and of its value.
struct Entry {
    path: String,
    key: Range<usize>,
    value: Range<usize>,
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

fn walk_table(t: &DeTable<'_>, prefix: &str, out: &mut Vec<Entry>) {
    for (k, v) in t.iter() {
        let path = join(prefix, k.get_ref());
        out.push(Entry {
            path: path.clone(),
            key: k.span(),
            value: v.span(),
        });
        walk_value(v.get_ref(), &path, out);
    }
}

fn walk_value(v: &DeValue<'_>, path: &str, out: &mut Vec<Entry>) {
    match v {
        DeValue::Table(t) => walk_table(t, path, out),
        DeValue::Array(a) => {
            for (i, el) in a.iter().enumerate() {
                let p = format!("{path}[{i}]");
                out.push(Entry {
                    path: p.clone(),
                    key: el.span(),
                    value: el.span(),
                });
                walk_value(el.get_ref(), &p, out);
            }
        }
        _ => {}
    }
}

/// The innermost entry whose key or value span holds `pos`.
fn entry_at(entries: &[Entry], pos: usize) -> Option<&Entry> {
    let holds = |r: &Range<usize>| r.start <= pos && (pos < r.end || r.start == r.end);
    entries
        .iter()
        .filter_map(|e| {
            [&e.key, &e.value]
                .into_iter()
                .filter(|r| holds(r))
                .map(|r| r.len())
                .min()
                .map(|len| (len, e))
        })
        // on a tie (an array of tables and its first element share the `[[header]]`), the
        // deeper path
        .min_by_key(|(len, e)| (*len, std::cmp::Reverse(e.path.len())))
        .map(|(_, e)| e)
}

/// Names between backticks in a serde message, in order.
fn backticked(s: &str) -> Vec<&str> {
    s.split('`').skip(1).step_by(2).collect()
}

/// Turn a serde error of the raw layer into a [`MachineError`] with the field's path.
fn serde_error(
    e: &toml::de::Error,
    file: &Path,
    lines: &LineIndex<'_>,
    entries: &[Entry],
) -> MachineError {
    let msg = e.message().trim();
    let span = e.span();
    let entry = span.as_ref().and_then(|s| entry_at(entries, s.start));
    let mut location = span.as_ref().map(|s| lines.location(s.start));
    let mut field = entry.map(|e| e.path.clone());
    let message = if let Some(rest) = msg.strip_prefix("unknown field ") {
        let names = backticked(rest);
        let (bad, allowed) = names.split_first().map_or(("", &[][..]), |(b, a)| (*b, a));
        // the span is the unknown key's, or (inline tables read by our own visitors) the
        // table's: then the key is one level down
        let found = field.clone().unwrap_or_default();
        let child = join(&found, bad);
        let table = if let Some(e) = entries.iter().find(|e| e.path == child) {
            location = Some(lines.location(e.key.start));
            field = Some(child);
            found
        } else {
            found
                .rfind('.')
                .map_or(String::new(), |i| found[..i].to_string())
        };
        let table = if table.is_empty() {
            "the top level".to_string()
        } else {
            table
        };
        let mut m = format!(
            "unknown key `{bad}` in {table}; the keys allowed here are: {}",
            allowed.join(", ")
        );
        if let Some(best) = closest(bad, allowed) {
            m.push_str(&format!(". Did you mean `{best}`?"));
        } else {
            m.push_str(". Remove it or check the spelling");
        }
        m
    } else if let Some(rest) = msg.strip_prefix("missing field ") {
        let name = backticked(rest).first().copied().unwrap_or("?").to_string();
        let table = field.clone().unwrap_or_default();
        let m = if table.is_empty() {
            format!(
                "the required table or key `{name}` is missing; add it (see examples/drum-washer/machine.toml)"
            )
        } else {
            format!("the required key `{name}` is missing in {table}; add `{name} = ...`")
        };
        field = Some(join(&table, &name));
        m
    } else if let Some(rest) = msg
        .strip_prefix("invalid type: ")
        .or_else(|| msg.strip_prefix("invalid value: "))
    {
        let rest = rest
            .replace("expected usize", "expected a whole number >= 0")
            .replace("expected u64", "expected a whole number >= 0")
            .replace("expected f64", "expected a number");
        format!("wrong type: got {rest}")
    } else {
        msg.to_string()
    };
    MachineError {
        file: file.to_path_buf(),
        location,
        field,
        message,
    }
}

/// Levenshtein distance (characters).
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Words that are easy to reach for instead of ours.
const SYNONYMS: &[(&str, &str)] = &[
    ("fix", "ground"),
    ("support", "ground"),
    ("supports", "ground"),
    ("thickness", "sections"),
    ("k", "stiffness"),
    ("c", "damping"),
    ("center", "centre"),
    ("center_of_mass", "centre_of_mass"),
    ("cog", "centre_of_mass"),
    ("profile", "speed_profile"),
    ("springs", "spring"),
    ("dampers", "damper"),
    ("bushings", "bushing"),
    ("interfaces", "interface"),
    ("sweeps", "sweep"),
    ("reduced", "reduced_body"),
    ("design_variables", "design_variable"),
    ("hotspots", "hot_spots"),
    ("optimization", "optimisation"),
    ("optimize", "optimisation"),
    ("optimise", "optimisation"),
    ("dvs", "design_variable"),
];

/// The allowed name closest to `bad` (a typo or a synonym), if any is close.
pub(crate) fn closest<'a>(bad: &str, allowed: &[&'a str]) -> Option<&'a str> {
    let lower = bad.to_lowercase();
    if let Some((_, to)) = SYNONYMS.iter().find(|(from, _)| *from == lower)
        && let Some(a) = allowed.iter().find(|a| *a == to)
    {
        return Some(a);
    }
    allowed
        .iter()
        .map(|a| (distance(&lower, a), *a))
        .filter(|(d, a)| *d <= (a.chars().count() / 3).max(1))
        .min_by_key(|(d, _)| *d)
        .map(|(_, a)| a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_are_one_based_and_count_characters() {
        let t = "a = 1\nbé = \"x\"\n";
        let l = LineIndex::new(t);
        assert_eq!(l.location(0), Location { line: 1, column: 1 });
        assert_eq!(l.location(6), Location { line: 2, column: 1 });
        // byte 10 is the '=' after "bé " (é is two bytes): column 4 in characters
        assert_eq!(l.location(10), Location { line: 2, column: 4 });
    }

    #[test]
    fn typos_and_synonyms_find_the_allowed_key() {
        let allowed = ["stiffness", "preload", "free_length", "from", "to"];
        assert_eq!(closest("stifness", &allowed), Some("stiffness"));
        assert_eq!(closest("k", &allowed), Some("stiffness"));
        assert_eq!(closest("pre_load", &allowed), Some("preload"));
        assert_eq!(closest("colour", &allowed), None);
        assert_eq!(distance("kitten", "sitting"), 3);
    }
}
