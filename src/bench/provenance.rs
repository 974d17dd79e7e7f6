//! Where a benchmark ran: the commit and compiler that built wavetrace, the
//! instruction set it was compiled for, the CPU, the thread counts and the
//! date. Every result and baseline carries one; two results whose
//! provenance differs (other than by date) are compared with a note saying how.

use serde::{Deserialize, Serialize};
use std::process::Command;

#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// `git rev-parse HEAD` of the source tree wavetrace was built from,
    /// `-dirty` appended when tracked files differ from it; `unknown`
    /// without git or outside a checkout.
    pub commit: String,
    /// `rustc --version` of the compiler that built this binary (recorded at build time).
    pub rustc: String,
    /// The target features this binary was compiled to use (of those
    /// [`crate::math::cpu`] knows).
    pub target_features: Vec<String>,
    /// `model name` from /proc/cpuinfo, or `unknown`.
    pub cpu: String,
    /// Logical CPUs available to this process.
    pub cores: usize,
    /// The worker-thread counts measured.
    pub threads: Vec<usize>,
    /// When the run started, RFC 3339 in UTC.
    pub date: String,
}

/// The compiler version build.rs recorded.
pub const RUSTC_VERSION: &str = match option_env!("WAVETRACE_RUSTC_VERSION") {
    Some(v) => v,
    None => "unknown",
};

impl Provenance {
    /// The provenance of a run made now, by this binary, with these thread counts.
    pub fn here(threads: Vec<usize>) -> Self {
        Provenance {
            commit: commit(),
            rustc: RUSTC_VERSION.to_string(),
            target_features: crate::math::cpu::compiled_features().into_iter().map(String::from).collect(),
            cpu: cpu_model(),
            cores: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
            threads,
            date: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
        }
    }

    /// How `other` differs from `self`, one phrase per field (the date
    /// excepted, which always differs): empty when the two runs are comparable.
    pub fn differences(&self, other: &Provenance) -> Vec<String> {
        let mut v = Vec::new();
        let mut field = |name: &str, a: String, b: String| {
            if a != b {
                v.push(format!("{name} {a} vs {b}"));
            }
        };
        field("commit", self.commit.clone(), other.commit.clone());
        field("rustc", self.rustc.clone(), other.rustc.clone());
        field("target features", self.target_features.join(","), other.target_features.join(","));
        field("cpu", self.cpu.clone(), other.cpu.clone());
        field("cores", self.cores.to_string(), other.cores.to_string());
        let list = |t: &[usize]| t.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(",");
        field("threads", list(&self.threads), list(&other.threads));
        v
    }
}

/// The commit of the source tree this crate was compiled from, asked of git
/// at run time (asking at build time would rebuild the crate at every commit).
fn commit() -> String {
    let dir = env!("CARGO_MANIFEST_DIR");
    let git = |args: &[&str]| {
        Command::new("git")
            .arg("-C")
            .arg(dir)
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match git(&["rev-parse", "HEAD"]) {
        Some(c) if !c.is_empty() => {
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{c}-dirty")
            } else {
                c
            }
        }
        _ => "unknown".to_string(),
    }
}

/// The CPU's `model name` from /proc/cpuinfo, or `unknown`.
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".to_string())
}
