//! Running a provisioning command and keeping the end of what it printed for the error.

use crate::ProvisionError;
use std::process::Command;

/// What a finished command reported.
pub(crate) struct Ran {
    pub ok: bool,
    /// Exit status as text ("exit status: 1").
    pub status: String,
    /// The last lines of stdout and stderr together.
    pub tail: String,
}

/// How many of a failed command's last lines an error shows.
const TAIL_LINES: usize = 20;

/// Runs `cmd` to completion, capturing its output; `what` names it in an error.
pub(crate) fn run(cmd: &mut Command, what: &str) -> Result<Ran, ProvisionError> {
    let out = cmd
        .output()
        .map_err(|e| ProvisionError::io(format!("cannot run {what}"), e))?;
    let mut text = String::from_utf8_lossy(&out.stdout).into_owned();
    text.push_str(&String::from_utf8_lossy(&out.stderr));
    Ok(Ran {
        ok: out.status.success(),
        status: out.status.to_string(),
        tail: last_lines(&text, TAIL_LINES),
    })
}

/// The last `n` non-empty lines of `text`.
pub(crate) fn last_lines(text: &str, n: usize) -> String {
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

#[cfg(test)]
mod tests {
    #[test]
    fn keeps_the_last_non_empty_lines() {
        assert_eq!(super::last_lines("a\n\nb\nc\n", 2), "b\nc");
        assert_eq!(super::last_lines("a\n", 5), "a");
    }
}
