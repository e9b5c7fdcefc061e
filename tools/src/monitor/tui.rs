//! The interactive monitor's loop: the terminal set up (raw mode, alternate screen) and
//! restored however it ends (quit, SIGTERM or SIGINT, error or panic), frames drained every
//! few ms, the screen drawn ten times a second, keys read.

use super::app::{Action, App, Key};
use super::error::MonitorError;
use super::source::Source;
use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
use std::time::{Duration, Instant};

/// Longest wait for a key between two drains: well inside the telemetry buffer (256 frames,
/// 25.6 ms at 10 kHz).
const POLL: Duration = Duration::from_millis(5);
/// Between two screens.
const DRAW_EVERY: Duration = Duration::from_millis(100);
/// Between two looks at the node list for arms that came or went.
const DISCOVER_EVERY: Duration = Duration::from_secs(1);

/// Restores the terminal when dropped (a `?` or a return); ratatui's panic hook (installed by
/// `ratatui::try_init`) restores it on a panic.
struct Restore;

impl Drop for Restore {
    fn drop(&mut self) {
        ratatui::restore();
    }
}

fn key_of(code: KeyCode, modifiers: KeyModifiers) -> Option<Key> {
    Some(match code {
        KeyCode::Char('c') if modifiers.contains(KeyModifiers::CONTROL) => Key::Interrupt,
        KeyCode::Char(c) => Key::Char(c),
        KeyCode::Tab | KeyCode::Right | KeyCode::Down => Key::Next,
        KeyCode::BackTab | KeyCode::Left | KeyCode::Up => Key::Previous,
        KeyCode::Esc => Key::Cancel,
        _ => return None,
    })
}

/// Whether a terminal event is waiting (up to [`POLL`]). A signal that interrupts the wait is
/// no event: the loop then sees the termination flag, instead of ending on an error.
fn poll_key() -> std::io::Result<bool> {
    match event::poll(POLL) {
        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => Ok(false),
        other => other,
    }
}

/// Runs the monitor of `arm` (or of every live arm) of `source` until `q`, SIGTERM or SIGINT.
pub fn run(mut source: Source, arm: Option<&str>) -> Result<(), MonitorError> {
    // Refuse before the terminal is taken over, so the error reads as a normal line.
    let only = match arm {
        Some(a) => Some(source.require_live(a)?),
        None => {
            source.require_any()?;
            None
        }
    };
    let mut app = App::new(source, only.as_deref());
    app.discover();
    // `kill` (or a service manager) ends the monitor like `q`: with the signal's default
    // action the process would die with the terminal still raw and on the alternate screen.
    // (Ctrl-C in raw mode is a key, read below, not a signal.)
    let stop = armloop_rt::install_termination_flag()?;
    let mut terminal = ratatui::try_init()?;
    let _restore = Restore;
    let mut last_draw: Option<Instant> = None;
    let mut last_discovery = Instant::now();
    loop {
        if stop.is_raised() {
            break;
        }
        app.drain();
        if last_draw.is_none_or(|t| t.elapsed() >= DRAW_EVERY) {
            terminal.draw(|f| super::draw::draw(f, &mut app))?;
            last_draw = Some(Instant::now());
        }
        if poll_key()? {
            match event::read()? {
                Event::Key(k) if k.kind == KeyEventKind::Press => {
                    if let Some(key) = key_of(k.code, k.modifiers) {
                        match app.on_key(key) {
                            Some(Action::Quit) => break,
                            Some(Action::Send { arm, kind }) => app.send(arm, kind),
                            None => {}
                        }
                    }
                    last_draw = None;
                }
                Event::Resize(..) => last_draw = None,
                _ => {}
            }
        }
        if last_discovery.elapsed() >= DISCOVER_EVERY {
            app.discover();
            last_discovery = Instant::now();
        }
    }
    terminal.show_cursor()?;
    Ok(())
}

/// `armloop monitor [ARM]`: exit 0 on `q`, SIGTERM or SIGINT, 1 with one line on stderr on
/// an error.
pub fn command(source: Source, arm: Option<&str>) -> std::process::ExitCode {
    match run(source, arm) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("armloop monitor: {e}");
            std::process::ExitCode::from(1)
        }
    }
}
