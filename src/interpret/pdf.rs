//! `report.pdf`: the HTML report printed by a headless Chromium, where one is installed. The
//! page's print style gives every page its running header (the document and whether the data
//! were simulated) and its number; Chromium's own header and footer are off.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The environment variable that names the browser command, overriding the search of `PATH`.
pub const CHROMIUM_VARIABLE: &str = "FLUXCAMP_CHROMIUM";

/// The commands tried on `PATH`, in order.
const CANDIDATES: &[&str] = &[
    "chromium",
    "chromium-browser",
    "google-chrome",
    "google-chrome-stable",
];

/// How long one rendering may take before it is abandoned.
pub const RENDER_TIMEOUT: Duration = Duration::from_secs(180);

/// The browser to print with: [`CHROMIUM_VARIABLE`] if set, else the first of the usual
/// commands found on `PATH`.
pub fn find_chromium() -> Option<PathBuf> {
    if let Some(named) = std::env::var_os(CHROMIUM_VARIABLE).filter(|v| !v.is_empty()) {
        return Some(PathBuf::from(named));
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .flat_map(|dir| CANDIDATES.iter().map(move |c| dir.join(c)))
        .find(|candidate| candidate.is_file())
}

/// Prints `html` to `pdf` with `chromium`; the error says what went wrong, for a warning.
pub fn print_to_pdf(chromium: &Path, html: &Path, pdf: &Path) -> Result<(), String> {
    let html = std::fs::canonicalize(html).map_err(|e| format!("{}: {e}", html.display()))?;
    // A fresh profile per launch: Chromium refuses one another instance holds.
    let profile = Profile::new().map_err(|e| format!("no temporary profile: {e}"))?;
    let mut child = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--no-first-run",
            "--no-pdf-header-footer",
            "--run-all-compositor-stages-before-draw",
        ])
        .arg(format!("--user-data-dir={}", profile.0.display()))
        .arg(format!("--print-to-pdf={}", pdf.display()))
        .arg(format!("file://{}", html.display()))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", chromium.display()))?;
    let started = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if started.elapsed() > RENDER_TIMEOUT => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!(
                    "{} did not finish within {} s",
                    chromium.display(),
                    RENDER_TIMEOUT.as_secs()
                ));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(50)),
            Err(e) => return Err(format!("cannot wait for {}: {e}", chromium.display())),
        }
    };
    if !status.success() {
        return Err(format!("{} exited with {status}", chromium.display()));
    }
    match std::fs::read(pdf) {
        Ok(bytes) if bytes.starts_with(b"%PDF") => Ok(()),
        Ok(_) => Err(format!("{} wrote no PDF", chromium.display())),
        Err(e) => Err(format!("{} wrote no PDF: {e}", chromium.display())),
    }
}

/// The number of pages of a PDF Chromium wrote (its page objects, which it writes
/// uncompressed), for the run's summary.
pub fn page_count(pdf: &[u8]) -> usize {
    let needle = b"/Type /Page";
    pdf.windows(needle.len() + 1)
        .filter(|w| &w[..needle.len()] == needle && w[needle.len()] != b's')
        .count()
}

/// A temporary browser profile, removed when dropped.
struct Profile(PathBuf);

impl Profile {
    fn new() -> std::io::Result<Self> {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let dir =
            std::env::temp_dir().join(format!("fluxcamp-chromium-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        Ok(Profile(dir))
    }
}

impl Drop for Profile {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
