//! What the app remembers between runs: window size, layout, theme and the
//! last scenario, in `$XDG_CONFIG_HOME/intertrack/gui.json` (or
//! `~/.config/intertrack/gui.json`).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Why the settings could not be saved.
#[derive(Debug, thiserror::Error)]
pub enum SettingsError {
    /// Neither `XDG_CONFIG_HOME` nor `HOME` is set.
    #[error("no configuration directory: set XDG_CONFIG_HOME or HOME")]
    NoConfigDir,
    /// Writing the file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

/// Remembered state. Unknown or missing fields fall back to the defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Inner window size in logical points.
    pub window_size: [u32; 2],
    /// `world`, `phase` or `both`.
    pub layout: String,
    /// Dark theme.
    pub dark: bool,
    /// Show the continuous baseline.
    pub ghost: bool,
    /// The last scenario as TOML (restored when no `--scenario` is given).
    pub last_scenario_toml: Option<String>,
    /// Where it was loaded from, if a file.
    pub last_scenario_path: Option<PathBuf>,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            window_size: [1280, 800],
            layout: "both".into(),
            dark: false,
            ghost: true,
            last_scenario_toml: None,
            last_scenario_path: None,
        }
    }
}

impl Settings {
    /// The settings file, from `XDG_CONFIG_HOME` or `HOME`.
    pub fn default_path() -> Option<PathBuf> {
        let base = match std::env::var_os("XDG_CONFIG_HOME") {
            Some(x) if !x.is_empty() => PathBuf::from(x),
            _ => PathBuf::from(std::env::var_os("HOME")?).join(".config"),
        };
        Some(base.join("intertrack").join("gui.json"))
    }

    /// Reads the settings; a missing or unreadable file gives the defaults.
    pub fn load(path: &Path) -> Settings {
        std::fs::read_to_string(path)
            .ok()
            .and_then(|text| serde_json::from_str(&text).ok())
            .unwrap_or_default()
    }

    /// Writes the settings (creating the directory).
    pub fn save(&self, path: &Path) -> Result<(), SettingsError> {
        let io = |source| SettingsError::Io {
            path: path.to_path_buf(),
            source,
        };
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| io(std::io::Error::other(e.to_string())))?;
        let tmp = path.with_extension("json.tmp");
        std::fs::write(&tmp, text).map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_defaults_for_garbage() {
        let dir = std::env::temp_dir().join(format!("intertrack-settings-{}", std::process::id()));
        let path = dir.join("gui.json");
        let s = Settings {
            window_size: [900, 700],
            dark: true,
            ..Settings::default()
        };
        s.save(&path).expect("save");
        assert_eq!(Settings::load(&path), s);
        std::fs::write(&path, "not json").expect("write");
        assert_eq!(Settings::load(&path), Settings::default());
        let _ = std::fs::remove_dir_all(dir);
    }
}
