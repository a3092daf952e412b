//! An output folder written as one set: a lock beside it (`.<name>.lock`, holding the pid) so
//! that two processes never write the same folder, the files written into a temporary
//! folder beside it (`.<name>.tmp-<pid>`), then renamed into place, so that a run killed
//! while writing never leaves a mixed set (a new trajectory with an old energy.csv).

use std::path::{Path, PathBuf};

/// A locked output folder being written.
pub struct OutputSet {
    target: PathBuf,
    tmp: PathBuf,
    lock: PathBuf,
    /// The files this run writes (others already in the folder are kept).
    names: Vec<String>,
}

fn split(target: &Path) -> Result<(PathBuf, String), String> {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .filter(|n| n != "." && n != "..")
        .ok_or_else(|| {
            format!(
                "--out {}: must name a folder (not '.', '..' or a root)",
                target.display()
            )
        })?;
    let parent = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf();
    Ok((parent, name))
}

/// Whether process `pid` is alive.
fn alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        // SAFETY: kill with signal 0 only checks whether the process exists.
        let r = unsafe { libc::kill(pid as libc::pid_t, 0) };
        r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}

impl OutputSet {
    /// Locks `target` (refusing when a live process holds it), checks that its folder can be
    /// written, removes the temporaries of earlier runs that were killed, and makes the
    /// temporary folder. Called before the simulation, so a bad `--out` fails at once.
    pub fn begin(target: &Path) -> Result<Self, String> {
        if target.exists() && !target.is_dir() {
            return Err(format!(
                "--out {}: exists and is not a folder",
                target.display()
            ));
        }
        let (parent, name) = split(target)?;
        std::fs::create_dir_all(&parent).map_err(|e| {
            format!(
                "--out {}: cannot create folder {}: {e}",
                target.display(),
                parent.display()
            )
        })?;
        let lock = parent.join(format!(".{name}.lock"));
        let me = std::process::id();
        for attempt in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&lock)
            {
                Ok(mut f) => {
                    use std::io::Write;
                    writeln!(f, "{me}").map_err(|e| {
                        format!(
                            "--out {}: cannot write {}: {e}",
                            target.display(),
                            lock.display()
                        )
                    })?;
                    break;
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && attempt == 0 => {
                    let other = std::fs::read_to_string(&lock)
                        .ok()
                        .and_then(|s| s.trim().parse::<u32>().ok());
                    match other {
                        Some(pid) if pid != me && alive(pid) => {
                            return Err(format!(
                                "--out {}: another sprung process (pid {pid}) is writing there \
                                 (lock {}); wait for it to finish or choose another --out",
                                target.display(),
                                lock.display()
                            ));
                        }
                        // Left by a process that is gone: take it over.
                        _ => {
                            let _ = std::fs::remove_file(&lock);
                        }
                    }
                }
                Err(e) => {
                    return Err(format!(
                        "--out {}: cannot write in {}: {e}",
                        target.display(),
                        parent.display()
                    ));
                }
            }
        }
        let set = Self {
            target: target.to_path_buf(),
            tmp: parent.join(format!(".{name}.tmp-{me}")),
            lock,
            names: Vec::new(),
        };
        // With the lock held, any temporary of this folder belongs to a run that died.
        if let Ok(entries) = std::fs::read_dir(&parent) {
            let prefixes = [format!(".{name}.tmp-"), format!(".{name}.old-")];
            for e in entries.flatten() {
                let n = e.file_name().to_string_lossy().into_owned();
                if prefixes.iter().any(|p| n.starts_with(p.as_str())) {
                    let _ = std::fs::remove_dir_all(e.path());
                }
            }
        }
        std::fs::create_dir_all(&set.tmp).map_err(|e| {
            format!(
                "--out {}: cannot create a folder in {}: {e}",
                target.display(),
                parent.display()
            )
        })?;
        Ok(set)
    }

    /// Where to write file `name` of the set.
    pub fn file(&mut self, name: &str) -> PathBuf {
        self.names.push(name.to_string());
        self.tmp.join(name)
    }

    /// Where file `name` will be once the set is in place.
    pub fn final_path(&self, name: &str) -> PathBuf {
        self.target.join(name)
    }

    /// Puts the set in place: files of the old folder that this run does not write are moved
    /// into the new one, the old folder is renamed aside, the new one renamed into place,
    /// and the old one removed.
    pub fn commit(self) -> Result<(), String> {
        let fail =
            |e: std::io::Error| format!("cannot put {} in place: {e}", self.target.display());
        if self.target.is_dir() {
            for e in std::fs::read_dir(&self.target).map_err(fail)?.flatten() {
                let n = e.file_name().to_string_lossy().into_owned();
                if !self.names.contains(&n) {
                    std::fs::rename(e.path(), self.tmp.join(&n)).map_err(fail)?;
                }
            }
            let (parent, name) = split(&self.target)?;
            let old = parent.join(format!(".{name}.old-{}", std::process::id()));
            std::fs::rename(&self.target, &old).map_err(fail)?;
            std::fs::rename(&self.tmp, &self.target).map_err(fail)?;
            let _ = std::fs::remove_dir_all(&old);
        } else {
            std::fs::rename(&self.tmp, &self.target).map_err(fail)?;
        }
        Ok(())
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        // After a commit the temporary is gone; after a failure it is removed here.
        let _ = std::fs::remove_dir_all(&self.tmp);
        let _ = std::fs::remove_file(&self.lock);
    }
}
