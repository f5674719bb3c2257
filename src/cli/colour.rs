//! The command line's colour choice (`--color`, `NO_COLOR`), read by every command that draws
//! diagnostics: a leaf the commands and the parser both use.

use clap::ValueEnum;
use std::sync::OnceLock;

/// When messages use colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum ColorChoice {
    /// On a terminal, unless NO_COLOR is set and not empty.
    #[default]
    Auto,
    /// Always, even into a file or a pipe.
    Always,
    /// Never.
    Never,
}

/// The choice of the command line being run, read by the commands that draw diagnostics.
static COLOR: OnceLock<ColorChoice> = OnceLock::new();

/// Records the command line's choice, once, before a command runs.
pub(super) fn choose(choice: ColorChoice) {
    let _ = COLOR.set(choice);
}

/// Whether output to a stream that is (`terminal`) or is not a terminal gets colour, by the
/// command line's `--color` and `NO_COLOR`.
pub fn use_colour(terminal: bool) -> bool {
    match COLOR.get().copied().unwrap_or_default() {
        ColorChoice::Always => true,
        ColorChoice::Never => false,
        ColorChoice::Auto => terminal && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()),
    }
}

/// Whether diagnostics on the process's stderr get colour.
pub fn stderr_colour() -> bool {
    use std::io::IsTerminal;
    use_colour(std::io::stderr().is_terminal())
}
