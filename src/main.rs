//! The `wavetrace` command line (INTERFACE.md): render, compare, bench,
//! raytree, info, gen.

mod cli;

fn main() {
    // Like every Unix filter: a closed pipe (`wavetrace info x | head`) ends
    // the process quietly instead of failing a print.
    // SAFETY: resetting a signal disposition before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // A bug must not greet the user with a backtrace: one line, and exit 101.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        let loc = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
        eprintln!("error: internal error{loc}: {msg} (please report this with the scene and command)");
    }));
    std::process::exit(cli::run());
}
