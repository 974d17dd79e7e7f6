//! What the binary does without Embree: one line, and exit 2 unless told
//! to skip (`--skip-if-missing` anywhere in the arguments, or
//! `EMBREE_COMPARE_SKIP=1`), then exit 0 with a line saying it skipped.

/// The exit status and the line for arguments `args` and the skip variable.
pub fn decide(args: &[String], skip_var: Option<&str>) -> (i32, String) {
    let skip = args.iter().any(|a| a == "--skip-if-missing") || skip_var == Some("1");
    if skip {
        (0, "embree-compare: skipped: Embree is not installed (apt-get install libembree-dev)".to_string())
    } else {
        (
            2,
            "error: embree-compare was built without Embree, so nothing was compared: apt-get install libembree-dev \
             (or set EMBREE_DIR) and rebuild; pass --skip-if-missing or set EMBREE_COMPARE_SKIP=1 to exit 0 instead"
                .to_string(),
        )
    }
}

/// Print the line (stderr for the error, stdout for the skip) and return the status.
pub fn report() -> i32 {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let var = std::env::var("EMBREE_COMPARE_SKIP").ok();
    let (code, line) = decide(&args, var.as_deref());
    if code == 0 {
        println!("{line}");
    } else {
        eprintln!("{line}");
    }
    code
}
