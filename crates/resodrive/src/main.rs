//! The `resodrive` command line.

mod cmd;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    resodrive::link_plugins();
    let cli = cmd::Cli::parse();
    match cmd::dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // A reader that went away (`| head`): stop quietly, with the status of a process
        // ended by SIGPIPE (128 + 13), as `cat` does.
        Err(e) if cmd::common::is_broken_pipe(&e) => ExitCode::from(141),
        Err(resodrive::core::Error::Interrupted) => {
            // 128 + the signal: 130 SIGINT, 143 SIGTERM, 129 SIGHUP.
            let signal = cmd::run::received_signal().map_or(2, |(n, _)| n);
            ExitCode::from((128 + signal) as u8)
        }
        Err(e) => {
            // Through a write that cannot panic: standard error may be closed too.
            use std::io::Write;
            let _ = writeln!(std::io::stderr(), "error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
