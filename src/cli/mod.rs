//! Command-line parsing and the subcommands. Exit status: 0 done, 1 a check
//! found a problem, 2 bad usage or input, 130 interrupted by SIGINT (143 by
//! SIGTERM).

mod args;
mod bench;
mod commands;
mod plot;
mod progress;
mod signals;

use args::{Cli, Command};
use clap::Parser;
use wavetrace::io as output;

pub const EXIT_OK: i32 = 0;
pub const EXIT_CHECK: i32 = 1;
pub const EXIT_INPUT: i32 = 2;

/// Parse the command line and run; returns the exit status. A command that
/// fails (exit 2) leaves none of its outputs behind: what it wrote before
/// the failure is removed, as on an interrupt.
pub fn run() -> i32 {
    // Ctrl-C and SIGTERM are ours from here on, loading included.
    let _ = commands::control();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            if !e.use_stderr() {
                // --help, --version
                let _ = e.print();
                return EXIT_OK;
            }
            // Usage errors too are one line that starts with `error:`.
            let text = e.render().to_string();
            let parts: Vec<&str> = text.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
            eprintln!("{}", parts.join("; "));
            return EXIT_INPUT;
        }
    };
    let r = match cli.command {
        Command::Render(a) => commands::render(&a),
        Command::Compare(a) => commands::compare(&a),
        Command::Bench(a) => bench::bench(&a),
        Command::Raytree(a) => commands::raytree(&a),
        Command::Info(a) => commands::info(&a),
        Command::Assemble(a) => commands::assemble(&a),
        Command::Gen(a) => commands::gen(&a),
    };
    match r {
        Ok(code) => {
            if !output::seal_outputs() {
                // An interrupt came first; its exit status (130, 143) wins.
                signals::park_forever();
            }
            code
        }
        Err(e) => {
            if signals::stopping() {
                signals::park_forever();
            }
            output::abandon_outputs();
            // One form for every message: `error: ...` (the library's own
            // say `error writing FILE: ...`), and one line each.
            for line in e.lines() {
                let msg = line.strip_prefix("error: ").or_else(|| line.strip_prefix("error ")).unwrap_or(line);
                eprintln!("error: {msg}");
            }
            EXIT_INPUT
        }
    }
}
