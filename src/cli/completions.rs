//! `frfkit completions SHELL` and `frfkit man`: shell completions (clap_complete) and man pages
//! (clap_mangen) generated from the same argument definitions as `--help`.

use super::common::Context;
use clap::CommandFactory;
use frfkit::io::OutputSet;
use frfkit::{Error, Result};
use std::path::{Path, PathBuf};

/// Print a shell completion script on stdout.
///
/// Examples:
///   frfkit completions bash > ~/.local/share/bash-completion/completions/frfkit
///   frfkit completions zsh > ~/.zfunc/_frfkit
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct CompletionsArgs {
    /// The shell
    #[arg(value_enum, value_name = "SHELL")]
    pub shell: clap_complete::Shell,
}

/// Write man pages: frfkit.1 and frfkit-SUBCOMMAND.1 for every subcommand.
///
/// Example:
///   frfkit man --out target/man && man -l target/man/frfkit-estimate-frf.1
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct ManArgs {
    /// Directory for the pages
    #[arg(short, long, value_name = "DIR", default_value = "man")]
    pub out: PathBuf,
}

pub fn completions(a: CompletionsArgs, ctx: &Context) -> crate::cli::error::CliResult<()> {
    if ctx.json {
        return Err(Error::usage("completions prints its script on standard output: no --json").into());
    }
    let mut cmd = super::Cli::command();
    let mut out = Vec::new();
    clap_complete::generate(a.shell, &mut cmd, "frfkit", &mut out);
    ctx.flush();
    super::common::print_stdout(&String::from_utf8_lossy(&out))?;
    Ok(())
}

fn render(cmd: &clap::Command) -> Result<Vec<u8>> {
    let mut buf = Vec::new();
    clap_mangen::Man::new(cmd.clone())
        .render(&mut buf)
        .map_err(|e| Error::io(Path::new("<man page>"), "render", &e))?;
    Ok(buf)
}

pub fn man(a: ManArgs, ctx: &Context) -> crate::cli::error::CliResult<()> {
    let cmd = super::Cli::command();
    let mut set = OutputSet::new();
    set.write_bytes(&a.out.join("frfkit.1"), &render(&cmd)?)?;
    let mut stack: Vec<(String, clap::Command)> =
        cmd.get_subcommands().map(|s| (format!("frfkit-{}", s.get_name()), s.clone())).collect();
    stack.reverse();
    while let Some((name, sub)) = stack.pop() {
        let page = sub.clone().name(name.clone());
        set.write_bytes(&a.out.join(format!("{name}.1")), &render(&page)?)?;
        let children: Vec<_> =
            sub.get_subcommands().map(|s| (format!("{name}-{}", s.get_name()), s.clone())).collect();
        stack.extend(children.into_iter().rev());
    }
    super::common::commit(ctx, set)?;
    Ok(())
}
