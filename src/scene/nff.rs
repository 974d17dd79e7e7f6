//! NFF loader (stub, filled in by the loader work).
use super::{Scene, SceneError};
use std::path::Path;
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    Err(SceneError::new(path, None, "NFF loader not yet written"))
}
