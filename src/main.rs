//! The `frfkit` binary: parse the command line, run the subcommand, map errors to exit codes.

mod cli;

fn main() {
    std::process::exit(cli::main(std::env::args_os().collect()));
}
