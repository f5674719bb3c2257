//! Where calibrated samples go, written so that no reader finds half a file: the rows stream
//! into a body file beside the output while the input is read; once the input's sha256 and
//! counts are known, the header and the body are put together under a temporary name, which is
//! then renamed to the output (or copied to standard output).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

use super::calibrated::Applied;
use super::calibrated::ApplyError;

/// Where `apply` writes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SamplesTarget {
    /// A file, written atomically; an existing one is the caller's to refuse.
    File(PathBuf),
    /// Standard output.
    Stdout,
}

impl SamplesTarget {
    /// The target as messages name it.
    pub fn shown(&self) -> String {
        match self {
            SamplesTarget::File(path) => path.display().to_string(),
            SamplesTarget::Stdout => "standard output".to_owned(),
        }
    }
}

/// A file removed when dropped, unless kept.
pub(super) struct Scratch {
    pub(super) path: PathBuf,
    keep: bool,
}

impl Scratch {
    /// A new scratch file beside `target` (see [`scratch_path`]), open for writing.
    pub(super) fn create(
        target: &SamplesTarget,
        suffix: &str,
    ) -> Result<(Scratch, File), ApplyError> {
        let path = scratch_path(target, suffix);
        let file = File::create(&path).map_err(|source| ApplyError::Write {
            what: target.shown(),
            source,
        })?;
        Ok((Scratch { path, keep: false }, file))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !self.keep {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Bytes written to the body file at a time.
const BODY_BUFFER_BYTES: usize = 1 << 20;

/// A scratch path beside `target` (or in the temporary folder for standard output), ending
/// in `suffix`, that no other `apply` of this process or another picks.
fn scratch_path(target: &SamplesTarget, suffix: &str) -> PathBuf {
    let unique = format!("{}-{suffix}", std::process::id());
    match target {
        SamplesTarget::File(path) => {
            let name = path
                .file_name()
                .map_or_else(|| "samples".into(), |n| n.to_string_lossy().into_owned());
            path.with_file_name(format!(".{name}.{unique}.partial"))
        }
        SamplesTarget::Stdout => {
            std::env::temp_dir().join(format!("fluxcamp-apply-{unique}.partial"))
        }
    }
}

/// Writes to `target` what `body` streams, after the header `header` makes of what `body`
/// returns; nothing is left at the target or beside it when either fails.
pub(super) fn write_streamed(
    target: &SamplesTarget,
    body: impl FnOnce(&mut BufWriter<File>) -> Result<Applied, ApplyError>,
    header: impl FnOnce(&Applied) -> Vec<u8>,
) -> Result<Applied, ApplyError> {
    let shown = target.shown();
    let failed = |source| ApplyError::Write {
        what: shown.clone(),
        source,
    };
    if let SamplesTarget::File(path) = target
        && let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty())
    {
        std::fs::create_dir_all(dir).map_err(failed)?;
    }
    let body_path = scratch_path(target, "body");
    let file = File::create(&body_path).map_err(failed)?;
    let body_file = Scratch {
        path: body_path,
        keep: false,
    };
    let mut writer = BufWriter::with_capacity(BODY_BUFFER_BYTES, file);
    let applied = body(&mut writer)?;
    let mut file = writer.into_inner().map_err(|e| failed(e.into_error()))?;
    file.flush().map_err(failed)?;
    let mut rows = File::open(&body_file.path).map_err(failed)?;
    let head = header(&applied);
    match target {
        SamplesTarget::Stdout => {
            let mut stdout = std::io::stdout().lock();
            stdout
                .write_all(&head)
                .and_then(|()| std::io::copy(&mut rows, &mut stdout).map(|_| ()))
                .and_then(|()| stdout.flush())
                .map_err(failed)?;
        }
        SamplesTarget::File(path) => {
            let mut whole = Scratch {
                path: scratch_path(target, "whole"),
                keep: false,
            };
            let mut out = File::create(&whole.path).map_err(failed)?;
            out.write_all(&head)
                .and_then(|()| std::io::copy(&mut rows, &mut out).map(|_| ()))
                .and_then(|()| out.sync_all())
                .and_then(|()| std::fs::rename(&whole.path, path))
                .map_err(failed)?;
            whole.keep = true;
        }
    }
    Ok(applied)
}

/// Writes to `target` what `write` writes: to a scratch file renamed to the target once whole,
/// or to standard output.
pub(super) fn write_assembled(
    target: &SamplesTarget,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), ApplyError> {
    let failed = |source| ApplyError::Write {
        what: target.shown(),
        source,
    };
    match target {
        SamplesTarget::Stdout => {
            let mut stdout = std::io::stdout().lock();
            write(&mut stdout)
                .and_then(|()| stdout.flush())
                .map_err(failed)
        }
        SamplesTarget::File(path) => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(failed)?;
            }
            let (mut whole, file) = Scratch::create(target, "whole")?;
            let mut out = BufWriter::with_capacity(BODY_BUFFER_BYTES, file);
            write(&mut out)
                .and_then(|()| out.into_inner().map_err(|e| e.into_error()))
                .and_then(|file| file.sync_all())
                .and_then(|()| std::fs::rename(&whole.path, path))
                .map_err(failed)?;
            whole.keep = true;
            Ok(())
        }
    }
}
