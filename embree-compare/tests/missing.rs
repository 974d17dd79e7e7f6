//! Without Embree the binary fails (exit 2, one `error:` line) unless told
//! to skip. Run where Embree is installed too: the test hook
//! `EMBREE_COMPARE_PRETEND_MISSING=1` makes the real build act as the stub
//! (a stub build ignores it: it is missing anyway).

use std::process::Command;

fn run(args: &[&str], skip_var: Option<&str>) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_embree-compare"));
    c.args(args).env("EMBREE_COMPARE_PRETEND_MISSING", "1").env_remove("EMBREE_COMPARE_SKIP");
    if let Some(v) = skip_var {
        c.env("EMBREE_COMPARE_SKIP", v);
    }
    c.output().unwrap()
}

#[test]
fn missing_embree_fails_unless_told_to_skip() {
    let o = run(&["data/spd/teapot_s1.nff"], None);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.starts_with("error: ") && err.contains("libembree-dev") && err.lines().count() == 1, "{err}");

    let o = run(&["data/spd/teapot_s1.nff", "--skip-if-missing"], None);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("skipped"));

    let o = run(&["data/spd/teapot_s1.nff"], Some("1"));
    assert_eq!(o.status.code(), Some(0));
    let o = run(&["data/spd/teapot_s1.nff"], Some("0"));
    assert_eq!(o.status.code(), Some(2));
}
