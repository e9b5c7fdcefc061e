//! The soak's resource samples: each daemon's resident set (`VmRSS` and `RssAnon` of
//! /proc/PID/status), the arm's iceoryx2 shared memory (the /dev/shm files named with this
//! root's prefix, `ipc_types::ipc_prefix`: iceoryx2 puts its segments there, not under the
//! root), and the run folder's disk use (allocated blocks, so sparse files count as they are).

use super::judge::Sample;
use std::os::unix::fs::MetadataExt;
use std::path::Path;

/// Where iceoryx2 0.10 creates its shared-memory segments on Linux.
pub const SHM_DIR: &str = "/dev/shm";

/// (`VmRSS`, `RssAnon`) of process `pid` (bytes), `None` if it is gone.
pub fn rss_bytes(pid: u32) -> Option<(u64, Option<u64>)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    Some((kb_field(&status, "VmRSS:")?, kb_field(&status, "RssAnon:")))
}

/// A `Name:   1234 kB` line of a /proc status file, in bytes.
pub fn kb_field(status: &str, name: &str) -> Option<u64> {
    let line = status.lines().find(|l| l.starts_with(name))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// (bytes allocated, files) of the /dev/shm files whose names start with `prefix`.
pub fn shm_use(dir: &Path, prefix: &str) -> (u64, u64) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return (0, 0);
    };
    entries
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
        .filter_map(|e| e.metadata().ok())
        .fold((0, 0), |(b, n), m| (b + m.blocks() * 512, n + 1))
}

/// Bytes allocated on disk by every file under `dir`, recursively.
pub fn disk_use(dir: &Path) -> u64 {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .flatten()
        .filter_map(|e| {
            let m = e.metadata().ok()?;
            Some(if m.is_dir() {
                disk_use(&e.path())
            } else {
                m.blocks() * 512
            })
        })
        .sum()
}

/// One sample at soak time `t_s`.
pub fn take(
    t_s: f64,
    controller_pid: u32,
    plant_pid: u32,
    shm_prefix: &str,
    run_dir: &Path,
) -> Sample {
    let (shm_bytes, shm_files) = shm_use(Path::new(SHM_DIR), shm_prefix);
    let c = rss_bytes(controller_pid);
    let p = rss_bytes(plant_pid);
    Sample {
        t_s,
        controller_rss: c.map(|r| r.0),
        plant_rss: p.map(|r| r.0),
        controller_rss_anon: c.and_then(|r| r.1),
        plant_rss_anon: p.and_then(|r| r.1),
        shm_bytes,
        shm_files,
        disk_bytes: disk_use(run_dir),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vm_rss_is_read_in_bytes() {
        let status =
            "Name:\tcontroller\nVmPeak:\t  9000 kB\nVmRSS:\t    4321 kB\nRssAnon:\t 100 kB\n";
        assert_eq!(kb_field(status, "VmRSS:"), Some(4321 * 1024));
        assert_eq!(kb_field(status, "RssAnon:"), Some(100 * 1024));
        assert_eq!(kb_field("Name:\tx\n", "VmRSS:"), None);
    }

    #[test]
    fn this_process_has_a_resident_set() {
        assert!(rss_bytes(std::process::id()).is_some_and(|(b, _)| b > 0));
    }

    #[test]
    fn disk_and_shm_use_count_what_is_there() {
        let dir = std::env::temp_dir().join(format!("soak-sample-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("sub")).expect("dir");
        std::fs::write(dir.join("a_x"), vec![1u8; 10_000]).expect("file");
        std::fs::write(dir.join("sub").join("b"), vec![1u8; 10_000]).expect("file");
        assert!(disk_use(&dir) >= 20_000);
        let (bytes, files) = shm_use(&dir, "a_");
        assert_eq!(files, 1);
        assert!(bytes >= 10_000);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
