//! SIGINT and SIGTERM, handled the same way at every stage of every command:
//! stop, remove the temporary files and outputs this process wrote, and exit
//! 130 (SIGINT) or 143 (SIGTERM) with one line saying so.
//!
//! The handler only stores to atomics (all it may safely do). While a render
//! loop runs ([`cooperative`]), which polls the render's cancel flag once per
//! row or tile, the handler sets that flag and the loop stops itself, so
//! `--save-partial` can write what is done. At every other stage (loading,
//! building the BVH, encoding and writing files, computing AOVs) nothing
//! polls a flag: a watcher thread sees the recorded signal, removes this
//! process's files ([`output::abandon_outputs`]) and exits at once.

use std::sync::atomic::{AtomicBool, AtomicI32, AtomicPtr, Ordering};
use std::sync::Arc;
use std::time::Duration;
use wavetrace::io as output;
use wavetrace::render::Control;

/// The first signal not yet acted on (0: none).
static PENDING: AtomicI32 = AtomicI32::new(0);
/// A render loop that polls the cancel flag is running.
static COOPERATIVE: AtomicBool = AtomicBool::new(false);
/// The watcher is removing this process's files and will exit.
static STOPPING: AtomicBool = AtomicBool::new(false);
/// The render's progress and cancel flag (from [`install`], never freed).
static CONTROL: AtomicPtr<Control> = AtomicPtr::new(std::ptr::null_mut());

/// How often the watcher looks for a signal: short next to a person's
/// patience, long next to the cost of a look.
const POLL: Duration = Duration::from_millis(10);

extern "C" fn on_signal(sig: libc::c_int) {
    // Atomic loads and stores are async-signal-safe; the rest waits for the watcher.
    let _ = PENDING.compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst);
    let control = CONTROL.load(Ordering::SeqCst);
    if COOPERATIVE.load(Ordering::SeqCst) && !control.is_null() {
        // SAFETY: `install` stored a pointer into an `Arc` it keeps alive for
        // the whole process; `cancel` is an atomic.
        unsafe { (*control).cancel.store(true, Ordering::SeqCst) };
    }
}

/// Installs the handlers and starts the watcher; `control` is the cancel
/// flag that render loops poll. Call once, before any other thread starts.
pub fn install(control: Arc<Control>) {
    // One reference is leaked into CONTROL, so the pointer never dangles.
    CONTROL.store(Arc::into_raw(control.clone()) as *mut Control, Ordering::SeqCst);
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: a zeroed `sigaction` is a valid value of the C struct; the
        // handler is an `extern "C" fn(c_int)` that only touches an atomic.
        unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            sa.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut sa.sa_mask);
            libc::sigaction(sig, &sa, std::ptr::null_mut());
        }
    }
    std::thread::spawn(move || loop {
        std::thread::sleep(POLL);
        let sig = PENDING.load(Ordering::SeqCst);
        if sig == 0 {
            continue;
        }
        if COOPERATIVE.load(Ordering::SeqCst) {
            // The handler set the flag already; this covers a signal that
            // came just before the loop started.
            control.cancel.store(true, Ordering::SeqCst);
        } else {
            stop_now(sig);
        }
    });
}

/// Removes what this process wrote and exits with `128 + sig`; does nothing
/// (and parks, leaving the exit to `main`) when the command already finished.
fn stop_now(sig: i32) {
    STOPPING.store(true, Ordering::SeqCst);
    if !output::abandon_outputs() {
        STOPPING.store(false, Ordering::SeqCst);
        park_forever();
    }
    eprintln!("interrupted ({}): stopped, no output written", name(sig));
    std::process::exit(128 + sig);
}

/// Whether an interrupt is ending the process: a write that failed because
/// of it is no error of its own (the exit status is the signal's).
pub fn stopping() -> bool {
    STOPPING.load(Ordering::SeqCst)
}

/// Leaves the exit to the thread that is already ending the process.
pub fn park_forever() -> ! {
    loop {
        std::thread::park();
    }
}

fn name(sig: i32) -> &'static str {
    if sig == libc::SIGTERM {
        "SIGTERM"
    } else {
        "SIGINT"
    }
}

/// Runs `f`, a render loop that polls the cancel flag, with signals turned
/// into that flag. Returns `f`'s result and the signal that arrived during
/// it, if any; that signal is taken, so the caller decides what follows
/// (a partial image, then its exit status `128 + sig`).
pub fn cooperative<T>(f: impl FnOnce() -> T) -> (T, Option<i32>) {
    COOPERATIVE.store(true, Ordering::SeqCst);
    let r = f();
    // Take the signal before leaving: one arriving after this is acted on
    // at once, as at any other stage.
    let sig = PENDING.swap(0, Ordering::SeqCst);
    COOPERATIVE.store(false, Ordering::SeqCst);
    (r, (sig != 0).then_some(sig))
}
