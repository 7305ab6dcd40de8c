//! The files one command writes: checked together before its work starts, written together
//! after it.
//!
//! A run can take minutes on a large mesh, so every output path is checked first: none is an
//! input or another output of the same run, none exists unless `--force`, each one's directory
//! exists, and a mesh output has a known extension. After the work each file is staged (written
//! complete into a temporary sibling) and only when every one is staged are they renamed into
//! place, so a failure while writing leaves no output of the run behind. (A rename that fails
//! after an earlier one succeeded, e.g. a file created meanwhile, leaves the earlier ones.)
//! An interrupt removes the staged files not yet renamed (`main`'s handler); the ones already
//! in place stay.

use std::path::{Path, PathBuf};

use delmesh::io::{self, Format, Staged, WriteError, WriteOptions};
use delmesh::Error;

/// The outputs of one run (see the [module docs](self)).
pub(crate) struct Outputs {
    force: bool,
    inputs: Vec<PathBuf>,
    planned: Vec<PathBuf>,
}

impl Outputs {
    /// Outputs that never replace `inputs`, and replace other existing files only with `force`.
    pub(crate) fn new(force: bool, inputs: &[&Path]) -> Self {
        Outputs {
            force,
            inputs: inputs.iter().map(|p| p.to_path_buf()).collect(),
            planned: Vec::new(),
        }
    }

    /// The write options of every output (`binary` for PLY and STL meshes).
    pub(crate) fn options(&self, binary: bool) -> WriteOptions {
        WriteOptions {
            overwrite: self.force,
            protected: self.inputs.clone(),
            binary,
        }
    }

    /// Plans an output file: refused if it is an input or an output already planned, exists
    /// without `--force`, or goes into a missing directory.
    pub(crate) fn plan(&mut self, path: &Path) -> Result<(), Error> {
        if self.planned.iter().any(|p| io::same_target(p, path)) {
            return Err(Error::Usage(format!(
                "{}: named for two outputs of the same run",
                path.display()
            )));
        }
        io::check_target(path, &self.options(false))?;
        self.planned.push(path.to_path_buf());
        Ok(())
    }

    /// Plans a mesh output: [`Self::plan`], and its extension must name a mesh format.
    pub(crate) fn plan_mesh(&mut self, path: &Path) -> Result<(), Error> {
        if Format::from_path(path).is_none() {
            return Err(WriteError::UnknownExtension {
                path: path.to_path_buf(),
            }
            .into());
        }
        self.plan(path)
    }
}

/// Puts staged files in place, in order (see the [module docs](self)).
pub(crate) fn persist_all(staged: Vec<Staged>) -> Result<(), Error> {
    for file in staged {
        file.persist()?;
    }
    Ok(())
}
