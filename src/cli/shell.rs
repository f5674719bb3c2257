//! `fluxcamp completions SHELL` and `fluxcamp man [COMMAND]`: what a package installs beside
//! the binary, generated from the same argument definitions the binary parses.

use std::io::Write;

/// Arguments of `fluxcamp completions`.
#[derive(Debug, Clone, clap::Args)]
pub struct CompletionsArgs {
    /// The shell to complete in.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// Arguments of `fluxcamp man`.
#[derive(Debug, Clone, clap::Args)]
pub struct ManArgs {
    /// A command's own page (`check`, `fmt`, …); the page of `fluxcamp` itself without one.
    #[arg(value_name = "COMMAND")]
    pub command: Option<String>,
}

/// Writes the completion script of `command` (the whole command line's definition) for
/// `args.shell` to `out`; returns the exit status.
pub fn completions_to(
    args: &CompletionsArgs,
    mut command: clap::Command,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> u8 {
    let mut script = Vec::new();
    clap_complete::generate(args.shell, &mut command, "fluxcamp", &mut script);
    finish(out.write_all(&script), err)
}

/// Writes the man page (roff) of `command` (the whole command line's definition) or of one of
/// its commands to `out`; an unknown command is exit status 2 with the commands listed.
pub fn man_to(
    args: &ManArgs,
    command: clap::Command,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> u8 {
    let (page, title) = match &args.command {
        None => (command, "fluxcamp".to_owned()),
        Some(name) => {
            let Some(sub) = command.find_subcommand(name).cloned() else {
                let names: Vec<&str> = command.get_subcommands().map(|c| c.get_name()).collect();
                let _ = writeln!(
                    err,
                    "error: `{}` is not a command of fluxcamp; the commands are {}",
                    super::common::shown_name(name),
                    names.join(", ")
                );
                return 2;
            };
            // The page is named as `man` finds it: fluxcamp-check(1).
            let title = format!("fluxcamp-{}", sub.get_name());
            let bin_name = format!("fluxcamp {}", sub.get_name());
            let sub = sub
                .bin_name(bin_name)
                .display_name(title.clone())
                .version(env!("CARGO_PKG_VERSION"));
            (sub, title)
        }
    };
    let mut roff = Vec::new();
    let rendered = clap_mangen::Man::new(page).title(title).render(&mut roff);
    finish(rendered.and_then(|()| out.write_all(&roff)), err)
}

fn finish(written: std::io::Result<()>, err: &mut dyn Write) -> u8 {
    match written {
        Ok(()) => 0,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => 0,
        Err(e) => {
            let _ = writeln!(err, "error: cannot write the output: {e}");
            2
        }
    }
}
