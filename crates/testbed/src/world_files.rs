//! Finding and loading world files for sweeps and traces: a path may be a `.ron` file, a folder of
//! them (taken in file-name order, which is the complexity order of `scenarios/paper`), or the short
//! name of a bundled world (`w7` or `w7-comb` finds `scenarios/paper/w7-comb.ron`).

use std::path::{Path, PathBuf};

use crate::sweep::SweepWorld;
use crate::TestbedError;

/// Where bundled paper worlds live, relative to the repository root (see [`bundled`]).
pub const PAPER_WORLDS: &str = "scenarios/paper";

/// A bundled folder (`scenarios/paper`, `scenarios/physics`): relative to the working directory
/// when it exists there (the repository root, as the README runs it); otherwise in the source
/// checkout this program was built from, so `cargo run` works from any folder of the checkout;
/// otherwise the relative path, whose absence the caller reports.
pub fn bundled(relative: &str) -> PathBuf {
    let here = PathBuf::from(relative);
    if here.is_dir() {
        return here;
    }
    // Cleaned (`…/crates/testbed/../../scenarios` → `…/scenarios`): the path shows in messages.
    let checkout = lexically_clean(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(relative),
    );
    if checkout.is_dir() {
        checkout
    } else {
        here
    }
}

/// `path` without `.` components and with each `name/..` pair removed, by its text alone: a name
/// for people to read, not a path to open (a symbolic link followed by `..` may lead elsewhere).
pub(crate) fn lexically_clean(path: &Path) -> PathBuf {
    use std::path::Component;
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir
                if matches!(out.components().next_back(), Some(Component::Normal(_))) =>
            {
                out.pop();
            }
            // `/..` is `/`.
            Component::ParentDir if out.has_root() && out.parent().is_none() => {}
            c => out.push(c),
        }
    }
    out
}

/// Expand paths into world files: folders become their `*.ron` files in name order; a
/// non-existent path without a separator is looked up as a world name in `bundled`.
pub fn expand(paths: &[PathBuf], bundled: &Path) -> Result<Vec<PathBuf>, TestbedError> {
    expand_folders(paths, bundled, ron_files)
}

/// The kinds of project file a command may be given, which look alike (`.ron`, comments, a
/// struct): a world, a scenario (which names a world, a robot and noise) and a robot description.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// A world file ([`world::World`]).
    World,
    /// A scenario file ([`crate::scenario::Scenario`]).
    Scenario,
    /// A robot description ([`hal::RobotSpec`]).
    Robot,
}

impl FileKind {
    /// The kind in words, with its article: `a world file`.
    #[must_use]
    pub fn described(self) -> &'static str {
        match self {
            Self::World => "a world file",
            Self::Scenario => "a scenario file",
            Self::Robot => "a robot description",
        }
    }

    /// The kind in words, plural: `world files`.
    #[must_use]
    pub fn plural(self) -> &'static str {
        match self {
            Self::World => "world files",
            Self::Scenario => "scenario files",
            Self::Robot => "robot descriptions",
        }
    }

    /// Whether `path` loads as this kind.
    fn loads(self, path: &Path) -> bool {
        match self {
            Self::World => world::World::load(path).is_ok(),
            Self::Scenario => crate::scenario::Scenario::load(path).is_ok(),
            Self::Robot => hal::RobotSpec::load(path).is_ok(),
        }
    }

    /// The other kind `path` is, when it does not load as `self` but loads as another.
    fn other_of(self, path: &Path) -> Option<FileKind> {
        if self.loads(path) {
            return None;
        }
        [Self::World, Self::Scenario, Self::Robot]
            .into_iter()
            .filter(|&k| k != self)
            .find(|k| k.loads(path))
    }
}

/// What [`expand_taking`] found.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Expanded {
    /// The files to load, in order.
    pub files: Vec<PathBuf>,
    /// Files of a folder given that are of another kind, in order, each with its kind.
    pub skipped: Vec<(PathBuf, FileKind)>,
}

/// [`expand`] for a command that takes files of kind `want`: a folder's files of another kind
/// are skipped, since a researcher keeps a scenario beside its world and robot files. A file
/// named on its own is always kept (loading it says what it is), and so is a folder's file that
/// loads as no kind, so that its own error is reported. A folder left with nothing is refused.
pub fn expand_taking(
    paths: &[PathBuf],
    bundled: &Path,
    want: FileKind,
) -> Result<Expanded, TestbedError> {
    let mut skipped = Vec::new();
    let files = expand_folders(paths, bundled, |dir| {
        let mut kept = Vec::new();
        let mut here = Vec::new();
        for f in ron_files(dir)? {
            match want.other_of(&f) {
                Some(kind) => here.push((f, kind)),
                None => kept.push(f),
            }
        }
        if kept.is_empty() && !here.is_empty() {
            let mut kinds: Vec<&str> = Vec::new();
            for (_, k) in &here {
                let words = if here.len() == 1 {
                    k.described()
                } else {
                    k.plural()
                };
                if !kinds.contains(&words) {
                    kinds.push(words);
                }
            }
            return Err(TestbedError::OnlyOtherKinds {
                dir: dir.to_path_buf(),
                want: want.described(),
                skipped: here.len(),
                kinds: kinds.join(" and "),
            });
        }
        skipped.append(&mut here);
        Ok(kept)
    })?;
    Ok(Expanded { files, skipped })
}

/// [`expand`], with `in_folder` listing the files a folder contributes.
fn expand_folders(
    paths: &[PathBuf],
    bundled: &Path,
    mut in_folder: impl FnMut(&Path) -> Result<Vec<PathBuf>, TestbedError>,
) -> Result<Vec<PathBuf>, TestbedError> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut in_dir = in_folder(p)?;
            if in_dir.is_empty() {
                return Err(TestbedError::NoWorlds(p.clone()));
            }
            files.append(&mut in_dir);
        } else if p.is_file() {
            files.push(p.clone());
        } else if let Ok(meta) = std::fs::metadata(p) {
            // It exists, so it is no bundled name: refused by what it is, not as "no such file".
            // A pipe (`<(…)`) too: a command may read an input twice (a run attaches its
            // scenario to its log), and a pipe gives its text only once.
            return Err(TestbedError::NotAFile {
                path: p.clone(),
                kind: special_kind(&meta),
            });
        } else {
            files.push(find_bundled(p, bundled)?);
        }
    }
    Ok(files)
}

/// What a path that is neither a file nor a folder is, in words.
#[cfg(unix)]
fn special_kind(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    if t.is_fifo() {
        "a pipe"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "a special file"
    }
}

#[cfg(not(unix))]
fn special_kind(_: &std::fs::Metadata) -> &'static str {
    "a special file"
}

fn ron_files(dir: &Path) -> Result<Vec<PathBuf>, TestbedError> {
    let read = std::fs::read_dir(dir).map_err(|source| TestbedError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut files = Vec::new();
    for entry in read {
        let entry = entry.map_err(|source| TestbedError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let path = entry.path();
        if path.extension().is_some_and(|e| e == "ron") && path.is_file() {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}

fn find_bundled(name: &Path, bundled: &Path) -> Result<PathBuf, TestbedError> {
    let candidates = ron_files(bundled).unwrap_or_default();
    let not_found = || TestbedError::WorldNotFound {
        name: name.to_path_buf(),
        bundled: bundled.to_path_buf(),
        hint: not_found_hint(name, bundled, &candidates),
    };
    let Some(stem) = name.to_str().filter(|s| !s.contains(['/', '\\'])) else {
        return Err(not_found());
    };
    // Exact file stem first, then a `wN-` prefix match (w7 -> w7-comb.ron).
    let by_stem = |p: &&PathBuf| p.file_stem().is_some_and(|s| s == stem);
    let by_prefix = |p: &&PathBuf| {
        p.file_stem()
            .and_then(|s| s.to_str())
            .is_some_and(|s| s.starts_with(&format!("{stem}-")))
    };
    candidates
        .iter()
        .find(by_stem)
        .or_else(|| candidates.iter().find(by_prefix))
        .cloned()
        .ok_or_else(not_found)
}

/// What a name that is neither a file nor a bundled name probably meant: a relative path typed
/// in another working directory (`scenarios/physics/corridor.ron` outside the checkout), a
/// bundled file's name with its extension (`w1-room.ron`), else a misspelling; and the bundled
/// names, so the message shows the way out.
fn not_found_hint(name: &Path, bundled: &Path, candidates: &[PathBuf]) -> String {
    let mut hint = String::new();
    // A relative path that exists from a folder above the bundled one: the checkout's root.
    let from_checkout = (bundled.is_absolute() && name.is_relative())
        .then(|| {
            bundled
                .ancestors()
                .skip(1)
                .map(|dir| dir.join(name))
                .find(|p| p.exists())
        })
        .flatten();
    // The name's file stem is a bundled file's (`w1-room.ron`, `elsewhere/w1-room.ron`).
    let by_stem = || {
        let stem = name.file_stem()?;
        candidates
            .iter()
            .find(|p| p.file_stem() == Some(stem))
            .cloned()
    };
    if let Some(meant) = from_checkout.or_else(by_stem) {
        hint.push_str(&format!(
            "; did you mean {} (a relative path is taken from the working directory)?",
            hal::source::shown(&meant)
        ));
    }
    let names: Vec<&str> = candidates
        .iter()
        .filter_map(|p| p.file_stem()?.to_str())
        .collect();
    if !names.is_empty() {
        hint.push_str(&format!("; bundled names: {}", names.join(", ")));
    }
    hint
}

/// Load world files and their default circumnavigations.
pub fn load(files: &[PathBuf]) -> Result<Vec<SweepWorld>, TestbedError> {
    files
        .iter()
        .map(|path| {
            let world = world::World::load(path)?;
            let circuit = world.default_circuit()?;
            Ok(SweepWorld {
                name: world.name.clone(),
                source: Some(path.clone()),
                circuit,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_lose_dots_and_dir_dot_dot_pairs() {
        let clean = |p: &str| lexically_clean(Path::new(p)).display().to_string();
        assert_eq!(
            clean("scenarios/physics/../paper/w1-room.ron"),
            "scenarios/paper/w1-room.ron"
        );
        assert_eq!(
            clean("/w/crates/testbed/../../scenarios/./physics/w2.ron"),
            "/w/scenarios/physics/w2.ron"
        );
        assert_eq!(clean("../../a/b"), "../../a/b");
        assert_eq!(clean("a/../../b"), "../b");
        assert_eq!(clean("/../a"), "/a");
        assert_eq!(clean("./a"), "a");
    }
}
