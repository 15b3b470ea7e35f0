//! Experiment output folders: JSON results, markdown reports, PNG figures.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{EvalError, Result};

/// Default parent folder of experiment outputs (`results/<name>/`).
pub const DEFAULT_RESULTS_DIR: &str = "results";

/// The folder one experiment writes into, and the files it wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputDir {
    dir: PathBuf,
    written: Vec<PathBuf>,
}

impl OutputDir {
    /// Create (if needed) `dir`.
    ///
    /// # Errors
    /// [`EvalError::Io`] when the folder cannot be created.
    pub fn create(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|source| EvalError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        Ok(OutputDir {
            dir: dir.to_path_buf(),
            written: Vec::new(),
        })
    }

    /// The default folder of experiment `name`: `results/<name>`.
    pub fn default_path(name: &str) -> PathBuf {
        Path::new(DEFAULT_RESULTS_DIR).join(name)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Path of `file` inside the folder (for figures drawn by the caller).
    pub fn file(&mut self, file: &str) -> PathBuf {
        let p = self.dir.join(file);
        self.written.push(p.clone());
        p
    }

    /// Files written so far, in order.
    pub fn written(&self) -> &[PathBuf] {
        &self.written
    }

    /// Write `value` as pretty JSON (struct fields in declaration order, so
    /// the same results give the same bytes) with a trailing newline.
    ///
    /// # Errors
    /// [`EvalError::Io`].
    pub fn write_json<T: Serialize>(&mut self, file: &str, value: &T) -> Result<PathBuf> {
        let path = self.file(file);
        let mut text = serde_json::to_string_pretty(value).map_err(|e| EvalError::Io {
            path: path.clone(),
            source: std::io::Error::other(e),
        })?;
        text.push('\n');
        write(&path, &text)?;
        Ok(path)
    }

    /// Write a text file (markdown).
    ///
    /// # Errors
    /// [`EvalError::Io`].
    pub fn write_text(&mut self, file: &str, text: &str) -> Result<PathBuf> {
        let path = self.file(file);
        write(&path, text)?;
        Ok(path)
    }
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|source| EvalError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Format a fraction in [0, 1] as a percentage with one decimal.
pub fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// Format an optional fraction as a percentage, `—` when absent.
pub fn pct_opt(x: Option<f64>) -> String {
    x.map_or_else(|| "—".to_string(), pct)
}
