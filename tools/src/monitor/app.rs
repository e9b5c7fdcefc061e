//! The monitor's state between two screens: the arms it follows (feed and view), which one is
//! selected, the re-arm confirmation, the status line and the keys' meaning. Keys are handled
//! by a plain function of this state (unit-tested); sending a request runs `armloop ctl`'s own
//! client (crate::service::ctl) on a helper thread so the screen keeps drawing meanwhile. The
//! arms come from a [`Source`] (this host's iceoryx2 channels or a bridge's zenoh keys); keys
//! that would send a request do nothing but say why when the source's [`Control`] is
//! disabled.

use super::arm_view::ArmView;
use super::source::{Control, Feed, Source};
use std::sync::mpsc::{channel, Receiver, Sender};

/// A key the monitor understands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Key {
    Char(char),
    Next,
    Previous,
    Cancel,
    Interrupt,
}

/// What a key asks the loop to do.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Action {
    /// Send control request `kind` to `arm`.
    Send {
        arm: String,
        kind: &'static str,
    },
    Quit,
}

/// One followed arm.
pub struct Followed {
    /// None while the arm's subscribers could not be opened (retried at each discovery).
    pub feed: Option<Feed>,
    /// The arm's label in its source (`arm`, or `host/arm` through a bridge).
    pub label: String,
    pub view: ArmView,
    /// Its controller process is listed alive.
    pub live: bool,
}

/// The whole monitor.
pub struct App {
    pub arms: Vec<Followed>,
    pub selected: usize,
    /// The one arm asked for on the command line (else every live arm is followed).
    pub only: Option<String>,
    /// `Some(arm)` while a re-arm of `arm` waits for y/n.
    pub confirm: Option<String>,
    /// The answer to the last request, or what the monitor is doing.
    pub line: String,
    /// Where the arms come from.
    pub source: Source,
    /// What the control keys may do (the source's, kept here so the keys need no I/O).
    pub control: Control,
    answers_tx: Sender<String>,
    answers: Receiver<String>,
}

impl App {
    /// A monitor of `only` (a label of `source`), or of every live arm.
    pub fn new(source: Source, only: Option<&str>) -> Self {
        let (answers_tx, answers) = channel();
        Self {
            arms: Vec::new(),
            selected: 0,
            only: only.map(str::to_string),
            confirm: None,
            line: String::new(),
            control: source.control(),
            source,
            answers_tx,
            answers,
        }
    }

    /// The selected arm's label.
    pub fn selected_arm(&self) -> Option<&str> {
        self.arms.get(self.selected).map(|a| a.label.as_str())
    }

    /// The line of keys, the control keys marked disabled when the source cannot send.
    pub fn keys_line(&self) -> String {
        match &self.control {
            Control::Local => "Tab/←/→ arm   s operator stop   r re-arm (y/n)   q quit".to_string(),
            Control::Disabled(_) => {
                "Tab/←/→ arm   s, r disabled (remote view)   q quit".to_string()
            }
        }
    }

    /// What a key does (no I/O).
    pub fn on_key(&mut self, key: Key) -> Option<Action> {
        if let Some(arm) = self.confirm.take() {
            return match key {
                Key::Char('y') | Key::Char('Y') => Some(Action::Send { arm, kind: "rearm" }),
                Key::Interrupt => Some(Action::Quit),
                _ => {
                    self.line = format!("re-arm of {arm} cancelled");
                    None
                }
            };
        }
        let n = self.arms.len();
        match key {
            Key::Char('q') | Key::Interrupt => Some(Action::Quit),
            Key::Next if n > 0 => {
                self.selected = (self.selected + 1) % n;
                None
            }
            Key::Previous if n > 0 => {
                self.selected = (self.selected + n - 1) % n;
                None
            }
            Key::Char('s') | Key::Char('r') if self.disabled_why().is_some() => {
                if let (Some(why), Some(a)) = (self.disabled_why(), self.selected_arm()) {
                    self.line = format!("{a}: {why}; `s` and `r` send nothing");
                }
                None
            }
            Key::Char('s') => self.selected_arm().map(|a| Action::Send {
                arm: a.to_string(),
                kind: "stop",
            }),
            Key::Char('r') => {
                if let Some(a) = self.selected_arm().map(str::to_string) {
                    self.line = format!("re-arm {a}? y to confirm, any other key cancels");
                    self.confirm = Some(a);
                }
                None
            }
            _ => None,
        }
    }

    fn disabled_why(&self) -> Option<&'static str> {
        match &self.control {
            Control::Local => None,
            Control::Disabled(why) => Some(*why),
        }
    }

    /// Sends `kind` to `arm` on a helper thread; its answer becomes the status line.
    pub fn send(&mut self, arm: String, kind: &'static str) {
        if let Some(why) = self.disabled_why() {
            self.line = format!("{kind} {arm}: not sent: {why}");
            return;
        }
        self.line = format!("{kind} {arm}: sent, waiting for the answer");
        let tx = self.answers_tx.clone();
        let what = format!("{kind} {arm}");
        let spawned = std::thread::Builder::new()
            .name("monitor-request".to_string())
            .spawn(move || {
                let line = match crate::service::ctl::request(&arm, kind, None, None) {
                    Ok(a) => format!("{arm} {}", a.render(kind)),
                    Err(e) => format!("{arm} {kind}: no answer: {e}"),
                };
                let _ = tx.send(line);
            });
        if let Err(e) = spawned {
            self.line = format!("{what}: cannot start the request: {e}");
        }
    }

    /// Takes the answers that arrived and every frame waiting.
    pub fn drain(&mut self) {
        while let Ok(line) = self.answers.try_recv() {
            self.line = line;
        }
        self.source.drain();
        for a in &mut self.arms {
            if let Some(f) = &mut a.feed {
                f.drain(&mut a.view);
            }
        }
    }

    /// Follows arms that came up, marks those whose controller is gone.
    pub fn discover(&mut self) {
        let live = self.source.live_arms();
        let wanted: Vec<String> = match &self.only {
            Some(a) => vec![a.clone()],
            None => live.clone(),
        };
        for label in wanted {
            if !self.arms.iter().any(|a| a.label == label) {
                self.arms.push(Followed {
                    feed: None,
                    view: self.source.view(&label),
                    label,
                    live: false,
                });
            }
        }
        for a in &mut self.arms {
            a.live = live.contains(&a.label);
            if a.live && a.feed.is_none() {
                match self.source.open(&a.label) {
                    Ok(f) => a.feed = Some(f),
                    Err(e) => self.line = format!("{}: {e}", a.label),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn app(arms: &[&str]) -> App {
        let mut app = App::new(Source::Local, None);
        for a in arms {
            app.arms.push(Followed {
                feed: None,
                view: ArmView::new(a),
                label: a.to_string(),
                live: true,
            });
        }
        app
    }

    #[test]
    fn rearm_needs_a_y_and_anything_else_cancels() {
        let mut app = app(&["arm0", "arm1"]);
        assert_eq!(app.on_key(Key::Char('r')), None);
        assert_eq!(app.confirm.as_deref(), Some("arm0"));
        assert_eq!(app.on_key(Key::Char('n')), None);
        assert_eq!(app.confirm, None);
        assert!(app.line.contains("cancelled"));
        // `s` during a confirmation cancels it; it does not stop.
        app.on_key(Key::Char('r'));
        assert_eq!(app.on_key(Key::Char('s')), None);
        app.on_key(Key::Next);
        app.on_key(Key::Char('r'));
        assert_eq!(
            app.on_key(Key::Char('y')),
            Some(Action::Send {
                arm: "arm1".to_string(),
                kind: "rearm"
            })
        );
    }

    #[test]
    fn a_disabled_source_sends_nothing_and_says_why() {
        let mut app = app(&["rig-a/arm0"]);
        app.control = Control::Disabled("remote view: no control");
        assert_eq!(app.on_key(Key::Char('s')), None);
        assert!(app.line.contains("remote view: no control"), "{}", app.line);
        assert_eq!(app.on_key(Key::Char('r')), None);
        assert_eq!(app.confirm, None, "no re-arm question either");
        assert!(app.keys_line().contains("disabled"));
        app.send("rig-a/arm0".to_string(), "stop");
        assert!(app.line.contains("not sent"), "{}", app.line);
        assert_eq!(app.on_key(Key::Char('q')), Some(Action::Quit));
    }

    #[test]
    fn stop_goes_to_the_selected_arm_and_q_quits() {
        let mut app = app(&["arm0", "arm1", "arm2"]);
        app.on_key(Key::Previous);
        assert_eq!(app.selected_arm(), Some("arm2"));
        assert_eq!(
            app.on_key(Key::Char('s')),
            Some(Action::Send {
                arm: "arm2".to_string(),
                kind: "stop"
            })
        );
        assert_eq!(app.on_key(Key::Char('q')), Some(Action::Quit));
        assert_eq!(app.on_key(Key::Interrupt), Some(Action::Quit));
        let mut none = self::app(&[]);
        assert_eq!(none.on_key(Key::Char('s')), None);
        assert_eq!(none.on_key(Key::Next), None);
    }
}
