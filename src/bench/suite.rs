//! The standard benchmark sets.
//!
//! - `spd`: seven of Eric Haines' Standard Procedural Databases (data/spd),
//!   under his rules for timing them: 513×513 eye rays (one per pixel) and a
//!   ray tree depth of 5 (SPD's README, "Timing").
//! - `scenes`: every scene of the repository's scenes/ at its own resolution.

use std::path::{Path, PathBuf};

/// The SPD files of the `spd` suite, in data/spd.
pub const SPD: [&str; 7] = ["balls_s4", "gears_s4", "mount_s6", "rings_s7", "teapot_s12", "tetra_s6", "tree_s11"];

/// Haines' frame: 513×513 eye rays.
pub const SPD_SIZE: u32 = 513;
/// Haines' ray tree depth.
pub const SPD_DEPTH: u32 = 5;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Suite {
    Spd,
    Scenes,
}

impl std::str::FromStr for Suite {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "spd" => Ok(Suite::Spd),
            "scenes" => Ok(Suite::Scenes),
            _ => Err(format!("unknown suite '{s}': use spd or scenes")),
        }
    }
}

impl Suite {
    pub fn name(self) -> &'static str {
        match self {
            Suite::Spd => "spd",
            Suite::Scenes => "scenes",
        }
    }

    /// The frame size and depth the suite prescribes (`None`: the scene's own size).
    pub fn frame(self) -> Option<(u32, u32, u32)> {
        match self {
            Suite::Spd => Some((SPD_SIZE, SPD_SIZE, SPD_DEPTH)),
            Suite::Scenes => None,
        }
    }

    /// The suite's scene files under `root` (a checkout of wavetrace), in a fixed order.
    pub fn files(self, root: &Path) -> Result<Vec<PathBuf>, String> {
        let files: Vec<PathBuf> = match self {
            Suite::Spd => SPD.iter().map(|n| root.join("data/spd").join(format!("{n}.nff"))).collect(),
            Suite::Scenes => {
                let dir = root.join("scenes");
                let rd = std::fs::read_dir(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
                let mut v: Vec<PathBuf> = rd
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "toml" || x == "nff"))
                    .collect();
                v.sort();
                v
            }
        };
        if let Some(missing) = files.iter().find(|p| !p.is_file()) {
            return Err(format!(
                "{}: suite {} needs this file; run from a wavetrace checkout",
                missing.display(),
                self.name()
            ));
        }
        Ok(files)
    }
}

/// The checkout the suites are read from: the current directory when it
/// holds `data/spd` and `scenes/`, else the source tree wavetrace was built from.
pub fn default_root() -> PathBuf {
    if Path::new("data/spd").is_dir() && Path::new("scenes").is_dir() {
        PathBuf::new()
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
    }
}
