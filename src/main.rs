//! The `wavetrace` command line (docs/INTERFACE.md): render, compare, bench,
//! raytree, info, gen.

mod cli;

/// Large blocks on huge pages (src/memory.rs): fewer page faults in a frame.
#[global_allocator]
static ALLOC: wavetrace::memory::LargePages = wavetrace::memory::LargePages;

/// The CPU check (src/math/cpu.rs), run by the C runtime before std's start-up
/// and `main`, both of which contain code compiled for the pinned
/// instruction set (.cargo/config.toml: AVX2, ...): a CPU without it gets
/// one error line and exit status 2 instead of SIGILL.
#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
#[used]
#[link_section = ".init_array"]
static CPU_CHECK: extern "C" fn() = wavetrace::math::cpu::require_compiled_features;

fn main() {
    // Elsewhere (not Linux) the C runtime's constructors are not used: the
    // check runs first thing here instead (on Linux it already ran, and
    // running it again costs a few bit tests).
    wavetrace::math::cpu::require_compiled_features();
    real_main()
}

/// Everything after the CPU check; never inlined into `main`.
#[inline(never)]
fn real_main() -> ! {
    // Like every Unix filter: a closed pipe (`wavetrace info x | head`) ends
    // the process quietly instead of failing a print.
    // SAFETY: resetting a signal disposition before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    wavetrace::memory::tune_system_allocator();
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
