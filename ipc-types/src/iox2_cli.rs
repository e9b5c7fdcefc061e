//! The iceoryx2 configuration file that lets iceoryx2's own tools (`iox2 service list`,
//! `iox2 node list`, `iox2 service hz ...`) see armloop's services and nodes.
//!
//! armloop builds its iceoryx2 configuration in code ([`crate::armloop_config`]): its own root
//! and a file prefix derived from that root, so that no config file on the host can make two
//! armloop processes disagree. iceoryx2's tools read a config file instead and fall back to
//! iceoryx2's defaults (`/tmp/iceoryx2/`, prefix `iox2_`), under which armloop's services do
//! not exist. This file carries the two values that differ; everything else armloop uses is
//! iceoryx2's default, which the tools take for the keys a file leaves out.

use crate::error::IpcError;
use crate::root::{ipc_prefix, ipc_root};

/// Where iceoryx2 0.10 looks for its config file, first match wins: `config/iceoryx2.toml`
/// below the current directory, then the user's `~/.config/iceoryx2/iceoryx2.toml`, then
/// `/etc/iceoryx2/iceoryx2.toml` (`iceoryx2::config::Config::global_config`).
pub const IOX2_LOCAL_CONFIG: &str = "config/iceoryx2.toml";

/// The config file text for this process's root (`ARMLOOP_IPC_ROOT` or the default).
pub fn iox2_config_toml() -> Result<String, IpcError> {
    let root = ipc_root()?;
    Ok(iox2_config_toml_for(&root))
}

/// The config file text for `root` (a root [`ipc_root`] accepted, so it needs no escaping:
/// only `a-z A-Z 0-9 / _ - .`).
pub fn iox2_config_toml_for(root: &str) -> String {
    format!(
        "# iceoryx2 configuration for armloop's iceoryx2 root {root}\n\
         # (written by `armloop iox2-config`; iceoryx2's tools read ./{IOX2_LOCAL_CONFIG} first,\n\
         # then ~/.config/iceoryx2/iceoryx2.toml, then /etc/iceoryx2/iceoryx2.toml).\n\
         # The prefix is derived from the root: another ARMLOOP_IPC_ROOT needs another file.\n\
         [global]\n\
         root-path = \"{root}\"\n\
         prefix = \"{prefix}\"\n",
        prefix = ipc_prefix(root)
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use iceoryx2::config::Config;
    use iceoryx2::prelude::{FilePath, SemanticString};

    /// iceoryx2's own loader reads the file into the root and prefix armloop's processes use,
    /// with every other value at the default armloop starts from.
    #[test]
    fn iceoryx2_reads_the_file_as_armloops_configuration() {
        let root = "/tmp/armloop-x1/";
        let dir = std::env::temp_dir().join(format!("armloop-iox2cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("iceoryx2.toml");
        std::fs::write(&file, iox2_config_toml_for(root)).unwrap();
        let path = FilePath::new(file.to_str().unwrap().as_bytes()).unwrap();
        let read = Config::from_file(&path).expect("iceoryx2 refused the file");
        assert_eq!(read.global.root_path().to_string(), root);
        assert_eq!(read.global.prefix.to_string(), ipc_prefix(root));
        let default = Config::default();
        assert_eq!(
            read.global.service.directory,
            default.global.service.directory
        );
        assert_eq!(read.global.node.directory, default.global.node.directory);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
