//! The start-up check that the CPU has the instruction-set extensions this
//! binary was compiled for.
//!
//! `.cargo/config.toml` pins `-C target-feature=+avx2,+sse4.2,+popcnt,+bmi1,
//! +bmi2,+lzcnt` on x86-64, so the compiler may use those instructions
//! anywhere in this crate and its dependencies. On a CPU without them the
//! first such instruction kills the process with SIGILL — or, for `lzcnt`
//! and `tzcnt`, which older CPUs decode as `bsr`/`bsf`, silently computes a
//! wrong answer. [`require_compiled_features`] runs before `main` and turns
//! that into one `error:` line and exit status 2, with the command
//! that builds a binary for any x86-64 CPU (README: "Building for other
//! CPUs").
//!
//! The check itself is compiled with the same flags, so it is written to
//! need nothing beyond baseline x86-64: CPUID and XGETBV read into scalars
//! ([`cpu_words`]; not `is_x86_feature_detected!`, which answers `true`
//! unlooked for every feature the build was compiled with), constant bit
//! tests, and static strings handed to `write(2)` — no formatting, no
//! allocation, no floating point. `scripts/check_startup_code.py`
//! disassembles the release binary and verifies that no instruction beyond
//! baseline x86-64 is reachable from it (or from any other `.init_array`
//! entry) by direct calls and jumps.
//!
//! That holds for the pinned flags. A `-C target-cpu=native` build checks
//! for everything it was compiled with too, but with AVX-512 enabled LLVM
//! uses mask-register instructions (`korb`, `kortestb`) in this very code,
//! so there the check is best effort.
//!
//! Why before `main`: std's start-up (`lang_start`) is generic, so part of
//! it is compiled in this crate with the pinned flags; with them it copies
//! its closure with a 256-bit AVX move before `main` is reached. An
//! `.init_array` entry runs before all of that.
//!
//! Test hook: `WAVETRACE_PRETEND_NO_AVX2=1` makes the check act as if the
//! CPU lacked AVX2 (only in a binary compiled to use it), so the refusal
//! can be tested on a machine that has AVX2 (`tests/cli.rs`). It can only
//! make the binary refuse to run, never let it run where it would not.

/// Generates, from one list, the table of known features (with whether this
/// build was compiled to use each) and the decision (unrolled: one constant
/// test per feature, no loops, arrays or variable shifts, which the
/// compiler could turn into AVX/BMI2 instructions).
macro_rules! known_features {
    ($($f:tt),* $(,)?) => {
        /// Every x86 extension the check knows, with `true` where this
        /// build was compiled to use it (`cfg!(target_feature = ...)`).
        /// Not all are pinned by `.cargo/config.toml`; a
        /// `-C target-cpu=native` build may enable any of them.
        pub const KNOWN: &[(&str, bool)] = &[$(($f, cfg!(target_feature = $f))),*];

        /// Calls `report` with each feature this binary was compiled to use
        /// that `detected` says the CPU lacks, in [`KNOWN`]'s order.
        #[inline(always)]
        fn for_each_missing(detected: impl Fn(&'static str) -> bool, mut report: impl FnMut(&'static str)) {
            $(if cfg!(target_feature = $f) && !detected($f) {
                report($f);
            })*
        }

    };
}

/// Calls macro `$m` with the name of every x86 extension the check knows
/// (one list, for the check and for its test against std's detection).
macro_rules! with_feature_names {
    ($m:ident) => {
        $m!(
            "sse3",
            "ssse3",
            "sse4.1",
            "sse4.2",
            "popcnt",
            "avx",
            "avx2",
            "fma",
            "f16c",
            "bmi1",
            "bmi2",
            "lzcnt",
            "movbe",
            "avx512f",
            "avx512cd",
            "avx512bw",
            "avx512dq",
            "avx512vl",
            "avx512ifma",
            "avx512vbmi",
            "avx512vbmi2",
            "avx512vnni",
            "avx512bitalg",
            "avx512vpopcntdq",
            "avx512bf16",
            "avx512fp16"
        );
    };
}

with_feature_names!(known_features);

/// What the CPU and OS report, as far as [`has`] needs it: CPUID leaves 1,
/// 7.0, 7.1 and 0x8000_0001, and XCR0 (which register states the OS saves).
/// Read directly, not with `is_x86_feature_detected!`: that macro answers
/// `true` without looking for every feature the build was compiled with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CpuWords {
    pub l1_ecx: u32,
    pub l1_edx: u32,
    pub l7_ebx: u32,
    pub l7_ecx: u32,
    pub l7_edx: u32,
    pub l7s1_eax: u32,
    pub e1_ecx: u32,
    pub xcr0: u64,
}

/// Whether a CPU reporting `w` can run code using feature `name` (the
/// names and rules of std's `is_x86_feature_detected!`: AVX-family
/// features also need the OS to save the YMM state, AVX-512 ones the
/// ZMM and mask states). Unknown names count as present.
#[inline(always)]
pub fn has(w: &CpuWords, name: &str) -> bool {
    let bit = |word: u32, b: u32| word & (1 << b) != 0;
    let os_avx = w.xcr0 & 0b110 == 0b110;
    let os_avx512 = os_avx && w.xcr0 & 0b1110_0000 == 0b1110_0000;
    match name {
        "sse3" => bit(w.l1_ecx, 0),
        "ssse3" => bit(w.l1_ecx, 9),
        "sse4.1" => bit(w.l1_ecx, 19),
        "sse4.2" => bit(w.l1_ecx, 20),
        "popcnt" => bit(w.l1_ecx, 23),
        "movbe" => bit(w.l1_ecx, 22),
        "avx" => os_avx && bit(w.l1_ecx, 28),
        "fma" => os_avx && bit(w.l1_ecx, 12),
        "f16c" => os_avx && bit(w.l1_ecx, 29),
        "avx2" => os_avx && bit(w.l7_ebx, 5),
        "bmi1" => bit(w.l7_ebx, 3),
        "bmi2" => bit(w.l7_ebx, 8),
        "lzcnt" => bit(w.e1_ecx, 5),
        "avx512f" => os_avx512 && bit(w.l7_ebx, 16),
        "avx512dq" => os_avx512 && bit(w.l7_ebx, 17),
        "avx512ifma" => os_avx512 && bit(w.l7_ebx, 21),
        "avx512cd" => os_avx512 && bit(w.l7_ebx, 28),
        "avx512bw" => os_avx512 && bit(w.l7_ebx, 30),
        "avx512vl" => os_avx512 && bit(w.l7_ebx, 31),
        "avx512vbmi" => os_avx512 && bit(w.l7_ecx, 1),
        "avx512vbmi2" => os_avx512 && bit(w.l7_ecx, 6),
        "avx512vnni" => os_avx512 && bit(w.l7_ecx, 11),
        "avx512bitalg" => os_avx512 && bit(w.l7_ecx, 12),
        "avx512vpopcntdq" => os_avx512 && bit(w.l7_ecx, 14),
        "avx512fp16" => os_avx512 && bit(w.l7_edx, 23),
        "avx512bf16" => os_avx512 && bit(w.l7s1_eax, 5),
        _ => true,
    }
}

/// The running CPU's [`CpuWords`] (CPUID and XGETBV, nothing else).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub fn cpu_words() -> CpuWords {
    use std::arch::x86_64::{__cpuid, __cpuid_count};
    // Every field is computed as a scalar and the struct built once at the
    // end: zero-initializing it first and filling it in gave a 128-bit
    // `vxorps` store (AVX) here, which is exactly what must not run yet.
    // SAFETY (all the unsafe blocks): CPUID exists on every x86-64 CPU, and
    // leaves above the reported maxima are not queried; XGETBV only runs
    // when CPUID says the OS enabled it (OSXSAVE).
    #[allow(unused_unsafe)]
    let max = unsafe { __cpuid(0) }.eax;
    #[allow(unused_unsafe)]
    let (l1_ecx, l1_edx) = if max >= 1 {
        let l1 = unsafe { __cpuid(1) };
        (l1.ecx, l1.edx)
    } else {
        (0, 0)
    };
    let xcr0 = if l1_ecx & (1 << 27) != 0 {
        let (lo, hi): (u32, u32);
        unsafe {
            std::arch::asm!("xgetbv", in("ecx") 0u32, out("eax") lo, out("edx") hi,
                options(nomem, nostack, preserves_flags));
        }
        (hi as u64) << 32 | lo as u64
    } else {
        0
    };
    #[allow(unused_unsafe)]
    let (l7_eax, l7_ebx, l7_ecx, l7_edx) = if max >= 7 {
        let l7 = unsafe { __cpuid_count(7, 0) };
        (l7.eax, l7.ebx, l7.ecx, l7.edx)
    } else {
        (0, 0, 0, 0)
    };
    #[allow(unused_unsafe)]
    let l7s1_eax = if l7_eax >= 1 { unsafe { __cpuid_count(7, 1) }.eax } else { 0 };
    #[allow(unused_unsafe)]
    let max_ext = unsafe { __cpuid(0x8000_0000) }.eax;
    #[allow(unused_unsafe)]
    let e1_ecx = if max_ext >= 0x8000_0001 { unsafe { __cpuid(0x8000_0001) }.ecx } else { 0 };
    CpuWords { l1_ecx, l1_edx, l7_ebx, l7_ecx, l7_edx, l7s1_eax, e1_ecx, xcr0 }
}

/// Elsewhere (32-bit x86 included) nothing is read, and
/// [`require_compiled_features`] checks nothing.
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
pub fn cpu_words() -> CpuWords {
    CpuWords::default()
}

/// The features this binary was compiled to use that `detected` (a feature
/// name → present on this CPU) says are absent, in [`KNOWN`]'s order. Empty
/// means the binary can run. The decision [`require_compiled_features`]
/// makes, as a pure function.
pub fn missing_features(detected: impl Fn(&str) -> bool) -> Vec<&'static str> {
    let mut v = Vec::new();
    for_each_missing(detected, |f| v.push(f));
    v
}

/// The features this binary was compiled to use, of those in [`KNOWN`].
pub fn compiled_features() -> Vec<&'static str> {
    missing_features(|_| false)
}

/// The refusal's wording; the missing features stand between the two
/// parts, separated by ", ".
pub const MESSAGE_HEAD: &str = "error: this CPU lacks ";
pub const MESSAGE_TAIL: &str = ", which this wavetrace binary was compiled to use \
(.cargo/config.toml pins AVX2 on x86-64); build one for any x86-64 CPU with \
RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build --release \
(RUSTFLAGS replaces the pinned flags; the images are bit-identical, rendering is slower; \
README: \"Building for other CPUs\")\n";

/// The test hook's variable (see the module documentation).
pub const PRETEND_VAR: &str = "WAVETRACE_PRETEND_NO_AVX2";

/// `write(2)` all of `bytes` to stderr, ignoring errors (there is nowhere
/// to report them).
#[inline(always)]
fn write_stderr(bytes: &[u8]) {
    let (mut p, mut n) = (bytes.as_ptr(), bytes.len());
    while n > 0 {
        // SAFETY: `p..p+n` lies inside `bytes`.
        let w = unsafe { libc::write(2, p.cast(), n) };
        if w <= 0 {
            return;
        }
        // SAFETY: 0 < w <= n, so the new range is still inside `bytes`.
        p = unsafe { p.add(w as usize) };
        n -= w as usize;
    }
}

/// Whether `WAVETRACE_PRETEND_NO_AVX2` is `1`, by `getenv(3)`: none of
/// std's (generic, hence compiled-here) string code.
#[inline(always)]
fn pretend_no_avx2() -> bool {
    // SAFETY: a NUL-terminated name; getenv returns NULL or a NUL-terminated
    // string, of which at most the first two bytes are read.
    unsafe {
        let v = libc::getenv(c"WAVETRACE_PRETEND_NO_AVX2".as_ptr());
        !v.is_null() && *v == b'1' as libc::c_char && *v.add(1) == 0
    }
}

/// Exit with status 2 and one `error:` line when the CPU lacks a feature
/// this binary was compiled to use; return otherwise. The binary runs it
/// before `main` (an `.init_array` entry in `src/main.rs`), before anything
/// else of this crate, its dependencies or std's generic start-up code
/// (compiled here, with the pinned flags) runs.
///
/// Never inlined, and written to need only baseline x86-64 instructions
/// (see the module documentation; `scripts/check_startup_code.py` checks
/// the machine code).
#[inline(never)]
pub extern "C" fn require_compiled_features() {
    if !cfg!(target_arch = "x86_64") {
        return;
    }
    let pretend = pretend_no_avx2();
    let words = cpu_words();
    let detected = |f: &'static str| has(&words, f) && !(pretend && f.len() == 4 && f.as_bytes() == b"avx2");
    let mut any = false;
    for_each_missing(detected, |_| any = true);
    if !any {
        return;
    }
    write_stderr(MESSAGE_HEAD.as_bytes());
    let mut first = true;
    for_each_missing(detected, |f| {
        if !first {
            write_stderr(b", ");
        }
        write_stderr(f.as_bytes());
        first = false;
    });
    write_stderr(MESSAGE_TAIL.as_bytes());
    // SAFETY: _exit ends the process at once; nothing needs flushing
    // (stderr was written directly) and no destructor or exit handler may
    // run code compiled for the missing instructions.
    unsafe { libc::_exit(2) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cpu_with_everything_is_accepted() {
        assert!(missing_features(|_| true).is_empty());
    }

    #[test]
    fn a_cpu_without_avx2_is_refused_exactly_when_the_build_uses_avx2() {
        let missing = missing_features(|f| f != "avx2");
        if cfg!(target_feature = "avx2") {
            assert_eq!(missing, ["avx2"]);
        } else {
            assert!(missing.is_empty(), "{missing:?}");
        }
    }

    #[test]
    fn a_baseline_cpu_lacks_every_compiled_feature_in_table_order() {
        // Baseline x86-64: SSE and SSE2 only, none of the table.
        let missing = missing_features(|_| false);
        let compiled: Vec<&str> = KNOWN.iter().filter(|k| k.1).map(|k| k.0).collect();
        assert_eq!(missing, compiled);
        assert_eq!(missing, compiled_features());
    }

    #[test]
    fn the_pinned_features_are_all_checked() {
        // What .cargo/config.toml pins on x86-64, and avx, which avx2 implies.
        let compiled = compiled_features();
        if cfg!(target_feature = "avx2") {
            for f in ["avx2", "avx", "sse4.2", "sse4.1", "ssse3", "sse3", "popcnt", "bmi1", "bmi2", "lzcnt"] {
                assert!(compiled.contains(&f), "{f} compiled in but not checked: {compiled:?}");
            }
        }
        let config = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/.cargo/config.toml")).unwrap();
        let pinned = config.lines().find(|l| l.starts_with("rustflags")).expect("the pinned rustflags line");
        let list = pinned.split("target-feature=").nth(1).unwrap().split('"').next().unwrap();
        for f in list.split(',') {
            let name = f.trim_start_matches('+');
            assert!(KNOWN.iter().any(|k| k.0 == name), "pinned feature {name} is not in cpu::KNOWN");
        }
    }

    #[test]
    fn only_compiled_features_can_be_missing() {
        // A CPU lacking everything but the compiled features is accepted.
        let compiled = compiled_features();
        assert!(missing_features(|f| compiled.contains(&f)).is_empty());
    }

    #[test]
    fn the_hook_variable_is_the_one_the_check_reads() {
        assert_eq!(PRETEND_VAR, "WAVETRACE_PRETEND_NO_AVX2");
    }

    #[test]
    fn unknown_names_count_as_present() {
        assert!(has(&CpuWords::default(), "no-such-feature"));
    }

    #[test]
    fn this_test_machine_has_what_the_tests_were_compiled_for() {
        // The test binary got here, so the check must agree.
        let w = cpu_words();
        assert!(missing_features(|f| has(&w, f)).is_empty(), "{:?} {w:x?}", missing_features(|f| has(&w, f)));
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_detection_agrees_with_std_where_std_really_looks() {
        // std's macro answers `true` unlooked for features compiled in; for
        // the others it reads CPUID, and must agree with `has`.
        let w = cpu_words();
        macro_rules! agree {
            ($($f:tt),*) => {$(
                if !cfg!(target_feature = $f) {
                    assert_eq!(has(&w, $f), std::arch::is_x86_feature_detected!($f), "{}: {w:x?}", $f);
                }
            )*};
        }
        with_feature_names!(agree);
        let known: Vec<&str> = KNOWN.iter().map(|k| k.0).collect();
        assert_eq!(known.len(), 26, "keep agree! in step with KNOWN");
    }

    #[test]
    fn avx_needs_the_os_to_save_ymm_and_avx512_zmm() {
        let all = CpuWords {
            l1_ecx: !0,
            l1_edx: !0,
            l7_ebx: !0,
            l7_ecx: !0,
            l7_edx: !0,
            l7s1_eax: !0,
            e1_ecx: !0,
            xcr0: 0xe7,
        };
        assert!(KNOWN.iter().all(|k| has(&all, k.0)));
        let no_ymm = CpuWords { xcr0: 0b011, ..all };
        for f in ["avx", "avx2", "fma", "f16c", "avx512f", "avx512vl"] {
            assert!(!has(&no_ymm, f), "{f}");
        }
        for f in ["sse4.2", "popcnt", "bmi1", "bmi2", "lzcnt"] {
            assert!(has(&no_ymm, f), "{f}");
        }
        let no_zmm = CpuWords { xcr0: 0b111, ..all };
        assert!(has(&no_zmm, "avx2") && !has(&no_zmm, "avx512f"));
        // Haswell-like: AVX2 but no AVX-512; Sandy Bridge: AVX, no AVX2/BMI.
        let sandy = CpuWords { l7_ebx: 0, e1_ecx: 0, ..no_zmm };
        let missing = missing_features(|f| has(&sandy, f));
        if cfg!(target_feature = "avx2") {
            for f in ["avx2", "bmi1", "bmi2", "lzcnt"] {
                assert!(missing.contains(&f), "{f}: {missing:?}");
            }
            assert!(!missing.contains(&"avx") && !missing.contains(&"sse4.2"), "{missing:?}");
        }
    }

    #[test]
    fn the_message_is_one_error_line() {
        assert!(MESSAGE_HEAD.starts_with("error: "));
        assert!(!MESSAGE_HEAD.contains('\n'));
        assert_eq!(MESSAGE_TAIL.find('\n'), Some(MESSAGE_TAIL.len() - 1));
        assert!(MESSAGE_TAIL.contains("RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build --release"));
    }
}
