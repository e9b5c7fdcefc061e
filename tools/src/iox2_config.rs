//! `armloop iox2-config`: the iceoryx2 config file that points iceoryx2's own tools (`iox2
//! service list`, `iox2 node list`, ...) at armloop's root and prefix, printed or written as
//! `DIR/config/iceoryx2.toml`, the first file those tools look for in their current directory.

use crate::ToolError;
use ipc_types::{iox2_config_toml, IOX2_LOCAL_CONFIG};
use std::path::Path;
use std::process::ExitCode;

/// Prints the config, or writes it below `write` (refusing to replace a different file unless
/// `force`).
pub fn command(write: Option<&Path>, force: bool) -> ExitCode {
    match run(write, force) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("armloop iox2-config: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(write: Option<&Path>, force: bool) -> Result<(), ToolError> {
    let text = iox2_config_toml()?;
    let Some(dir) = write else {
        print!("{text}");
        return Ok(());
    };
    let file = dir.join(IOX2_LOCAL_CONFIG);
    let failed = |reason: String| ToolError::File {
        file: file.display().to_string(),
        reason,
    };
    match std::fs::read_to_string(&file) {
        Ok(old) if old == text => {}
        Ok(_) if !force => {
            return Err(failed(
                "exists with other content (another root, or another program's iceoryx2 \
                 configuration); pass --force to replace it"
                    .to_string(),
            ))
        }
        Ok(_) => std::fs::write(&file, &text).map_err(|e| failed(e.to_string()))?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if let Some(parent) = file.parent() {
                std::fs::create_dir_all(parent).map_err(|e| failed(e.to_string()))?;
            }
            std::fs::write(&file, &text).map_err(|e| failed(e.to_string()))?;
        }
        Err(e) => return Err(failed(e.to_string())),
    }
    println!(
        "{}: written; run iceoryx2's tools from {} (e.g. `cd {} && iox2 service list`)",
        file.display(),
        dir.display(),
        dir.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Written once, written again unchanged, a foreign file refused without `--force` and
    /// left as it was, replaced with it.
    #[test]
    fn writes_keeps_a_foreign_file_and_replaces_it_only_when_forced() {
        let dir = std::env::temp_dir().join(format!("armloop-iox2w-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let file = dir.join(IOX2_LOCAL_CONFIG);
        run(Some(&dir), false).unwrap();
        let ours = std::fs::read_to_string(&file).unwrap();
        assert_eq!(ours, iox2_config_toml().unwrap());
        run(Some(&dir), false).unwrap();
        std::fs::write(&file, "[global]\nprefix = \"other_\"\n").unwrap();
        let refused = run(Some(&dir), false).unwrap_err().to_string();
        assert!(refused.contains("--force"), "{refused}");
        assert_eq!(
            std::fs::read_to_string(&file).unwrap(),
            "[global]\nprefix = \"other_\"\n"
        );
        run(Some(&dir), true).unwrap();
        assert_eq!(std::fs::read_to_string(&file).unwrap(), ours);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
