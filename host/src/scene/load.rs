//! TOML scene files (SPEC "Scene file"): parsing and validation. (Filled in by the scene work.)

use std::path::Path;

use super::Scene;

#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SceneError(pub String);

pub fn parse(_text: &str, _name: &str) -> Result<Scene, SceneError> {
    Err(SceneError("scene loading not written yet".into()))
}

pub fn load(path: &Path) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| SceneError(format!("{}: {e}", path.display())))?;
    parse(&text, &path.display().to_string())
}
