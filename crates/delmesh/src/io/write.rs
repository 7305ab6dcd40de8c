//! Writers: a temporary file in the target's directory, buffered, renamed into place.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use tempfile::NamedTempFile;

use super::{obj, off, ply, stl, Format};
use crate::soup::IndexedMesh;

/// How [`write_mesh`] and [`write_ply_with_scalar`] may write.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WriteOptions {
    /// Replace an existing file (default `false`: refuse).
    pub overwrite: bool,
    /// Paths that are never replaced, even with `overwrite` (the inputs); compared after
    /// canonicalisation, so `./a/../in.obj` and `in.obj` are the same file.
    pub protected: Vec<PathBuf>,
    /// Binary PLY (little endian) and binary STL (default `true`); ascii otherwise. OBJ and OFF
    /// are always text.
    pub binary: bool,
}

impl Default for WriteOptions {
    fn default() -> Self {
        Self {
            overwrite: false,
            protected: Vec::new(),
            binary: true,
        }
    }
}

/// A file could not be written. Every variant names the path.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The extension is not `.obj`, `.off`, `.ply` or `.stl`.
    #[error("{path}: unknown mesh file extension (expected .obj, .off, .ply or .stl)")]
    UnknownExtension {
        /// The target path.
        path: PathBuf,
    },
    /// The file exists and `overwrite` is off.
    #[error("{path}: refusing to overwrite an existing file (allow overwriting to replace it)")]
    Exists {
        /// The target path.
        path: PathBuf,
    },
    /// The file is one of the protected inputs.
    #[error("{path}: refusing to overwrite an input file")]
    Protected {
        /// The target path.
        path: PathBuf,
    },
    /// The directory the file would go into does not exist.
    #[error("{path}: the directory {dir} does not exist")]
    NoDirectory {
        /// The target path.
        path: PathBuf,
        /// Its directory.
        dir: PathBuf,
    },
    /// The mesh or the extra data cannot be written as asked.
    #[error("{path}: {problem}")]
    Invalid {
        /// The target path.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// The operating system refused.
    #[error("{path}: {source}")]
    Io {
        /// The target path (or its temporary sibling's directory).
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

/// Writes `mesh` to `path` in the format of its extension (case-insensitive).
///
/// Text formats print floats in shortest round-trip form, so reading back gives the same
/// `f64`s; binary PLY stores `f64` (exact); binary STL stores `f32` (exact only for values that
/// are `f32`s): its rounding can make a cocircular edge of a Delaunay mesh NLD, which
/// [`crate::delaunay::round_to_f32`], run on the mesh first, mends.
///
/// The data goes to a temporary file in `path`'s directory, which is renamed over `path` only
/// once complete; on any failure the temporary file is removed and `path` is untouched.
///
/// # Errors
/// [`WriteError::UnknownExtension`]; [`WriteError::Protected`] if `path` is one of
/// `opts.protected` (even with `overwrite`); [`WriteError::Exists`] if `path` exists and
/// `opts.overwrite` is off; [`WriteError::Invalid`] for an index out of range or a non-finite
/// coordinate; [`WriteError::Io`] for file-system failures.
pub fn write_mesh(path: &Path, mesh: &IndexedMesh, opts: &WriteOptions) -> Result<(), WriteError> {
    stage_mesh(path, mesh, opts)?.persist()
}

/// [`write_mesh`] up to the rename: the complete file in a temporary sibling of `path`, put in
/// place by [`Staged::persist`] (a command writing several files stages them all first).
///
/// # Errors
/// As [`write_mesh`].
pub fn stage_mesh(
    path: &Path,
    mesh: &IndexedMesh,
    opts: &WriteOptions,
) -> Result<Staged, WriteError> {
    let format = Format::from_path(path).ok_or_else(|| WriteError::UnknownExtension {
        path: path.to_path_buf(),
    })?;
    check_mesh(path, mesh)?;
    if format == Format::Stl && opts.binary {
        check_single_precision(path, mesh)?;
    }
    stage(path, opts, |w| match format {
        Format::Obj => obj::write(w, mesh),
        Format::Off => off::write(w, mesh),
        Format::Ply => ply::write(w, mesh, None, opts.binary),
        Format::Stl => stl::write(w, mesh, opts.binary),
    })
}

/// Writes `mesh` as PLY with one extra per-vertex `double` property `name` holding `values`
/// (e.g. a distance field), binary little endian unless `!opts.binary`.
///
/// # Errors
/// As [`write_mesh`], plus [`WriteError::Invalid`] if `path` is not `.ply`, if
/// `values.len() != mesh.positions.len()`, if a value is not finite, or if `name` is empty,
/// contains whitespace or non-ASCII, or is `x`, `y` or `z`.
pub fn write_ply_with_scalar(
    path: &Path,
    mesh: &IndexedMesh,
    name: &str,
    values: &[f64],
    opts: &WriteOptions,
) -> Result<(), WriteError> {
    let invalid = |problem: String| WriteError::Invalid {
        path: path.to_path_buf(),
        problem,
    };
    if Format::from_path(path) != Some(Format::Ply) {
        return Err(invalid(
            "a per-vertex scalar can only be written to a .ply file".into(),
        ));
    }
    if name.is_empty()
        || !name.bytes().all(|b| b.is_ascii_graphic())
        || ["x", "y", "z"].contains(&name)
    {
        return Err(invalid(format!(
            "{name:?} is not a usable PLY property name (non-empty printable ASCII without spaces, not x, y or z)"
        )));
    }
    if values.len() != mesh.positions.len() {
        return Err(invalid(format!(
            "{} values for {} vertices",
            values.len(),
            mesh.positions.len()
        )));
    }
    if let Some(v) = values.iter().position(|v| !v.is_finite()) {
        return Err(invalid(format!(
            "value of vertex {v} is {}, not finite",
            values[v]
        )));
    }
    check_mesh(path, mesh)?;
    write_atomic(path, opts, |w| {
        ply::write(w, mesh, Some((name, values)), opts.binary)
    })
}

/// The body shared by OFF and ASCII PLY: one line of shortest round-trip coordinates per vertex
/// (followed by its `scalar` value, if any), then one `3 a b c` line per triangle.
pub(super) fn write_ascii_rows(
    w: &mut impl Write,
    mesh: &IndexedMesh,
    scalar: Option<&[f64]>,
) -> std::io::Result<()> {
    let mut buf = ryu::Buffer::new();
    for (v, p) in mesh.positions.iter().enumerate() {
        let extra = scalar.map(|s| s[v]);
        for (k, &c) in p.iter().chain(extra.as_ref()).enumerate() {
            if k > 0 {
                w.write_all(b" ")?;
            }
            w.write_all(buf.format_finite(c).as_bytes())?;
        }
        w.write_all(b"\n")?;
    }
    for t in &mesh.triangles {
        writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?;
    }
    Ok(())
}

/// Binary STL keeps `f32` positions, and a reader welds equal ones: refuses a mesh two of
/// whose vertices (used by faces) lie apart but round to the same `f32` point (a small part far
/// from the origin), which would come back with fewer vertices and broken faces. Vertices that
/// already coincide are the mesh's own and pass. Run it before any rounding.
///
/// # Errors
/// [`WriteError::Invalid`] naming both vertices and the other formats.
pub fn check_single_precision(path: &Path, mesh: &IndexedMesh) -> Result<(), WriteError> {
    let mut used = vec![false; mesh.positions.len()];
    for t in &mesh.triangles {
        for &v in t {
            if let Some(u) = used.get_mut(v as usize) {
                *u = true;
            }
        }
    }
    // `+ 0.0` makes -0.0 and 0.0 one key, as a reader compares them.
    let key = |p: &[f64; 3]| p.map(|c| ((c as f32) + 0.0).to_bits());
    let mut seen: std::collections::HashMap<[u32; 3], usize> = Default::default();
    for (v, p) in mesh.positions.iter().enumerate().filter(|&(v, _)| used[v]) {
        let first = *seen.entry(key(p)).or_insert(v);
        if first != v && mesh.positions[first] != *p {
            let q = p.map(|c| c as f32);
            return Err(WriteError::Invalid {
                path: path.to_path_buf(),
                problem: format!(
                    "binary STL stores single precision: vertices {first} and {v} would both \
                     be ({}, {}, {}) and merge on reading; write .ply, .off or .obj (or ASCII \
                     STL), or move the mesh nearer the origin",
                    q[0], q[1], q[2]
                ),
            });
        }
    }
    Ok(())
}

fn check_mesh(path: &Path, mesh: &IndexedMesh) -> Result<(), WriteError> {
    mesh.check_arrays().map_err(|e| WriteError::Invalid {
        path: path.to_path_buf(),
        problem: e.to_string(),
    })
}

/// `path` made absolute with symlinks resolved, also when the file does not exist yet.
fn canonical(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = path.canonicalize() {
        return Some(p);
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    Some(parent.canonicalize().ok()?.join(path.file_name()?))
}

/// Whether `a` and `b` name the same file (after canonicalisation, also when neither exists
/// yet: `./out/../r.json` and `r.json` are the same).
pub fn same_target(a: &Path, b: &Path) -> bool {
    if a == b {
        return true;
    }
    let ca = canonical(a);
    ca.is_some() && ca == canonical(b)
}

/// The checks [`write_atomic`] makes before writing, for a caller that wants them before its
/// work: `path` is not protected, is not a directory, does not exist as a file unless
/// `opts.overwrite`, and its directory exists. A device or pipe, or anything under `/dev`
/// (`/dev/stdout`), is written in place and replaces no document, so it needs no `overwrite`.
///
/// # Errors
/// [`WriteError::Protected`], [`WriteError::Exists`], [`WriteError::NoDirectory`], or
/// [`WriteError::Invalid`] for a directory or a symbolic link to nothing.
pub fn check_target(path: &Path, opts: &WriteOptions) -> Result<(), WriteError> {
    checked_destination(path, opts).map(drop)
}

/// [`check_target`], and where the write lands.
fn checked_destination(path: &Path, opts: &WriteOptions) -> Result<Destination, WriteError> {
    if opts.protected.iter().any(|p| same_target(p, path)) {
        return Err(WriteError::Protected {
            path: path.to_path_buf(),
        });
    }
    match destination(path)? {
        Destination::File(_) if !opts.overwrite && path.symlink_metadata().is_ok() => {
            Err(WriteError::Exists {
                path: path.to_path_buf(),
            })
        }
        Destination::File(dest) if !directory(&dest).is_dir() => Err(WriteError::NoDirectory {
            path: path.to_path_buf(),
            dir: directory(&dest).to_path_buf(),
        }),
        found => Ok(found),
    }
}

/// Where writing a path lands.
enum Destination {
    /// A regular file, existing or not: replaced by a rename. A symbolic link's target, so
    /// that the link stays a link.
    File(PathBuf),
    /// A device, a pipe or a path under `/dev`: written in place, since it cannot be renamed
    /// over.
    Special(PathBuf),
}

fn destination(path: &Path) -> Result<Destination, WriteError> {
    let invalid = |problem: &str| WriteError::Invalid {
        path: path.to_path_buf(),
        problem: problem.into(),
    };
    // `/dev/stdout` may lead (through `/proc`) to a regular file the shell opened: a rename
    // would leave the shell's file empty, so whatever `/dev` holds is written in place.
    if path.starts_with("/dev") {
        return Ok(Destination::Special(path.to_path_buf()));
    }
    let Ok(link) = path.symlink_metadata() else {
        return Ok(Destination::File(path.to_path_buf()));
    };
    let meta = if link.file_type().is_symlink() {
        // Followed: `/dev/stdout` links to a pipe or terminal through `/proc`.
        path.metadata()
            .map_err(|_| invalid("is a symbolic link to a missing file"))?
    } else {
        link
    };
    if meta.is_dir() {
        Err(invalid("is a directory, not a file"))
    } else if meta.is_file() {
        let dest = path
            .canonicalize()
            .map_err(|e| invalid(&format!("cannot be resolved: {e}")))?;
        Ok(Destination::File(dest))
    } else {
        Ok(Destination::Special(path.to_path_buf()))
    }
}

/// The directory `path` goes into (`.` for a bare file name).
fn directory(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Writes any file the way meshes are written: into a temporary file beside `path`, synced,
/// then renamed into place and the directory synced; refusing a protected path always and an
/// existing one unless `opts.overwrite`. Reports, CSV files and pictures use it too.
///
/// # Errors
/// [`WriteError::Protected`], [`WriteError::Exists`], [`WriteError::NoDirectory`], or
/// [`WriteError::Io`] naming the path.
pub fn write_atomic(
    path: &Path,
    opts: &WriteOptions,
    body: impl FnOnce(&mut BufWriter<&mut File>) -> std::io::Result<()>,
) -> Result<(), WriteError> {
    stage(path, opts, body)?.persist()
}

/// A complete file in a temporary sibling of its target, synced, not yet in place: made by
/// [`stage`] or [`stage_mesh`], put in place by [`Staged::persist`]; dropped, it removes the
/// temporary file and leaves the target untouched. (A device or pipe target is staged in an
/// anonymous temporary file and copied into it by `persist`.)
#[derive(Debug)]
pub struct Staged {
    body: Body,
    /// The path as given, for messages.
    path: PathBuf,
    overwrite: bool,
}

#[derive(Debug)]
enum Body {
    /// Renamed onto `dest`. (`tmp` is dropped, removing the file, before `pending` is.)
    Sibling {
        tmp: NamedTempFile,
        dest: PathBuf,
        pending: Pending,
    },
    /// Copied into the device or pipe `dest`.
    Special { tmp: File, dest: PathBuf },
}

/// [`write_atomic`] up to the rename (see [`Staged`]).
///
/// # Errors
/// As [`write_atomic`].
pub fn stage(
    path: &Path,
    opts: &WriteOptions,
    body: impl FnOnce(&mut BufWriter<&mut File>) -> std::io::Result<()>,
) -> Result<Staged, WriteError> {
    let io = |source: std::io::Error| WriteError::Io {
        path: path.to_path_buf(),
        source,
    };
    // Dropping the temporary file on any early return deletes it.
    let mut tmp = match checked_destination(path, opts)? {
        Destination::File(dest) => {
            let tmp = NamedTempFile::new_in(directory(&dest)).map_err(io)?;
            let pending = Pending::new(tmp.path());
            Body::Sibling { tmp, dest, pending }
        }
        Destination::Special(dest) => Body::Special {
            tmp: tempfile::tempfile().map_err(io)?,
            dest,
        },
    };
    let special = matches!(tmp, Body::Special { .. });
    let file = match &mut tmp {
        Body::Sibling { tmp, .. } => tmp.as_file_mut(),
        Body::Special { tmp, .. } => tmp,
    };
    {
        let mut w = BufWriter::with_capacity(1 << 16, &mut *file);
        body(&mut w).map_err(io)?;
        w.flush().map_err(io)?;
    }
    if !special {
        #[cfg(unix)]
        {
            // NamedTempFile creates the file 0600; a mesh is an ordinary document.
            use std::os::unix::fs::PermissionsExt;
            file.set_permissions(std::fs::Permissions::from_mode(0o644))
                .map_err(io)?;
        }
        // Reach the disk before the rename, so a crash leaves the old file or the whole new one.
        file.sync_all().map_err(io)?;
    }
    Ok(Staged {
        body: tmp,
        path: path.to_path_buf(),
        overwrite: opts.overwrite,
    })
}

impl Staged {
    /// Renames the file into place and syncs the directory; without `overwrite`, fails if the
    /// target appeared since it was staged.
    ///
    /// # Errors
    /// [`WriteError::Exists`] or [`WriteError::Io`] naming the path.
    pub fn persist(self) -> Result<(), WriteError> {
        let path = self.path;
        let io = |source: std::io::Error| WriteError::Io {
            path: path.clone(),
            source,
        };
        match self.body {
            Body::Special { mut tmp, dest } => {
                use std::io::{Seek, SeekFrom};
                tmp.seek(SeekFrom::Start(0)).map_err(io)?;
                let mut out = std::fs::OpenOptions::new()
                    .write(true)
                    .open(&dest)
                    .map_err(io)?;
                std::io::copy(&mut tmp, &mut out).map_err(io)?;
                out.flush().map_err(io)
            }
            Body::Sibling {
                tmp,
                dest,
                pending: _pending,
            } => {
                let persisted = if self.overwrite {
                    tmp.persist(&dest).map(drop)
                } else {
                    // Also catches a file created between the check and now.
                    tmp.persist_noclobber(&dest).map(drop)
                };
                persisted.map_err(|e| {
                    if e.error.kind() == std::io::ErrorKind::AlreadyExists {
                        WriteError::Exists { path: path.clone() }
                    } else {
                        io(e.error)
                    }
                })?;
                sync_dir(directory(&dest)).map_err(io)
            }
        }
    }
}

/// The temporary siblings staged and neither renamed into place nor dropped yet. A process
/// ended by a signal runs no destructor, so a front end's signal handler removes them with
/// [`remove_staged_temporaries`].
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending_list() -> MutexGuard<'static, Vec<PathBuf>> {
    // A panic elsewhere while the list was held leaves it usable: it is only paths.
    PENDING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A temporary sibling's entry in [`PENDING`], for as long as the file may be left behind.
#[derive(Debug)]
struct Pending(PathBuf);

impl Pending {
    fn new(path: &Path) -> Self {
        pending_list().push(path.to_path_buf());
        Pending(path.to_path_buf())
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        let mut list = pending_list();
        if let Some(i) = list.iter().position(|p| *p == self.0) {
            list.swap_remove(i);
        }
    }
}

/// Removes every temporary file that a write of this process has staged and not yet renamed
/// into place or dropped; returns how many it removed. For a front end's signal handler
/// (the command line's Ctrl-C), just before the process exits: an interrupted run then
/// leaves no `.tmp` file next to its outputs. A file staged after it returns is not removed.
pub fn remove_staged_temporaries() -> usize {
    pending_list()
        .iter()
        .filter(|p| std::fs::remove_file(p).is_ok())
        .count()
}

/// Makes the rename itself durable: on POSIX the new directory entry reaches the disk only when
/// the directory is synced. Elsewhere (no directory handles) the rename is as durable as the OS
/// makes it.
fn sync_dir(dir: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        File::open(dir)?.sync_all()
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(())
    }
}
