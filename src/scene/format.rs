//! The project's TOML scene format (stub, filled in by the loader work).
use super::{Scene, SceneError};
use std::path::Path;
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    Err(SceneError::new(path, None, "TOML loader not yet written"))
}
