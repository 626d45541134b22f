//! Reports of a run: an output folder filled atomically ([`OutputDir`]), CSV tables
//! ([`Table`]), the JSON summary and the figures ([`figures`]).

pub mod figures;
pub mod plot;
pub mod studies;

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// An output folder written as a whole: files go into a sibling staging folder
/// `<out>.partial-<pid>`, and [`OutputDir::commit`] swaps it into place, so a failed run
/// leaves the previous results untouched and never a complete-looking half.
#[derive(Debug)]
pub struct OutputDir {
    out: PathBuf,
    staging: PathBuf,
    files: Vec<String>,
    committed: bool,
}

fn io<'a>(path: &'a Path, action: &'static str) -> impl FnOnce(std::io::Error) -> Error + 'a {
    move |source| Error::Io {
        path: path.to_path_buf(),
        action,
        source,
    }
}

impl OutputDir {
    /// Start writing the folder `out`.
    ///
    /// # Errors
    /// The staging folder cannot be created.
    pub fn create(out: &Path) -> Result<Self> {
        let name = out
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let staging = out.with_file_name(format!(".{name}.partial-{}", std::process::id()));
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(io(&staging, "cannot clear"))?;
        }
        std::fs::create_dir_all(&staging).map_err(io(&staging, "cannot create"))?;
        Ok(Self {
            out: out.to_path_buf(),
            staging,
            files: vec![],
            committed: false,
        })
    }

    /// Write the file `name` (a plain file name) with `bytes`.
    ///
    /// # Errors
    /// The write fails.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<()> {
        let p = self.staging.join(name);
        std::fs::write(&p, bytes).map_err(io(&p, "cannot write"))?;
        self.files.push(name.to_string());
        Ok(())
    }

    /// Names of the files written so far.
    pub fn files(&self) -> &[String] {
        &self.files
    }

    /// The final folder.
    pub fn path(&self) -> &Path {
        &self.out
    }

    /// Move the staging folder into place (the previous `out`, if any, is removed).
    ///
    /// # Errors
    /// A rename or removal fails; the staging folder is then left under its own name.
    pub fn commit(mut self) -> Result<PathBuf> {
        if self.out.exists() {
            let old = self
                .staging
                .with_file_name(format!(".previous-{}", std::process::id()));
            std::fs::rename(&self.out, &old).map_err(io(&self.out, "cannot replace"))?;
            std::fs::rename(&self.staging, &self.out).map_err(io(&self.out, "cannot create"))?;
            let _ = std::fs::remove_dir_all(&old);
        } else {
            if let Some(parent) = self.out.parent().filter(|p| !p.as_os_str().is_empty()) {
                std::fs::create_dir_all(parent).map_err(io(parent, "cannot create"))?;
            }
            std::fs::rename(&self.staging, &self.out).map_err(io(&self.out, "cannot create"))?;
        }
        self.committed = true;
        Ok(self.out.clone())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// A CSV table: a header and rows of cells (numbers written with full precision).
#[derive(Debug, Clone, Default)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

/// A CSV cell.
pub enum Cell<'a> {
    /// A number (shortest round-trip representation).
    Num(f64),
    /// Text.
    Text(&'a str),
}

impl Table {
    /// A table with these column names.
    pub fn new<S: Into<String>>(header: impl IntoIterator<Item = S>) -> Self {
        Self {
            header: header.into_iter().map(Into::into).collect(),
            rows: vec![],
        }
    }

    /// Append a row.
    pub fn row<'a>(&mut self, cells: impl IntoIterator<Item = Cell<'a>>) {
        self.rows.push(
            cells
                .into_iter()
                .map(|c| match c {
                    Cell::Num(v) if v.is_finite() => format!("{v:e}"),
                    Cell::Num(_) => String::new(),
                    Cell::Text(s) => s.to_string(),
                })
                .collect(),
        );
    }

    /// Append a row of numbers.
    pub fn nums(&mut self, v: impl IntoIterator<Item = f64>) {
        self.row(v.into_iter().map(Cell::Num));
    }

    /// CSV bytes (RFC 4180 quoting).
    pub fn to_csv(&self) -> Vec<u8> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&self.header).expect("in-memory CSV");
        for r in &self.rows {
            w.write_record(r).expect("in-memory CSV");
        }
        w.into_inner().expect("in-memory CSV")
    }
}
