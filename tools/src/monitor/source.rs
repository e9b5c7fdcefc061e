//! Where a monitor's frames come from: this host's iceoryx2 channels (crate::monitor::feed) or
//! a bridge's zenoh keys (crate::monitor::zenoh_feed). The snapshot and the terminal UI take
//! either through [`Source`] (which arms are live, a feed for one) and [`Feed`] (drain it into
//! an `ArmView`); what a key may send is [`Control`].

use super::arm_view::ArmView;
use super::error::MonitorError;
use super::feed::{self, ArmFeed};
use super::zenoh_feed::{ZenohFeed, ZenohSource};

/// The arms a monitor can follow, and how to open one.
pub enum Source {
    /// This host's arms, under this process's iceoryx2 root.
    Local,
    /// Every arm a bridge reaches, through one zenoh client session.
    Zenoh(Box<ZenohSource>),
}

/// One followed arm's frames.
pub enum Feed {
    Local(ArmFeed),
    Zenoh(ZenohFeed),
}

/// What the monitor's `s` and `r` keys can do for arms of this source.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Control {
    /// Requests go to the arm's controller through `armloop ctl`'s client
    /// (crate::service::ctl).
    Local,
    /// No requests: the keys are shown disabled, with why. Remote control (a request served
    /// by the bridge's queryable over TLS, issue 14) becomes a variant beside `Local` here,
    /// dispatched in `App::send`.
    Disabled(&'static str),
}

impl Source {
    /// The live arms' labels (`arm` here, `host/arm` through zenoh), sorted.
    pub fn live_arms(&mut self) -> Vec<String> {
        match self {
            Source::Local => feed::live_arms(),
            Source::Zenoh(z) => z.live_arms(),
        }
    }

    /// Refuses an arm (by label) that is not live; remotely, waits a little for it first.
    pub fn require_live(&mut self, label: &str) -> Result<String, MonitorError> {
        match self {
            Source::Local => feed::require_live(label).map(|()| label.to_string()),
            Source::Zenoh(z) => z.require_live(label),
        }
    }

    /// Every live arm; remotely, waits a little for the first; none is an error.
    pub fn require_any(&mut self) -> Result<Vec<String>, MonitorError> {
        match self {
            Source::Local => {
                let all = feed::live_arms();
                if all.is_empty() {
                    Err(MonitorError::NoArm)
                } else {
                    Ok(all)
                }
            }
            Source::Zenoh(z) => z.require_any(),
        }
    }

    /// Opens the feed of the arm labelled `label`.
    pub fn open(&self, label: &str) -> Result<Feed, MonitorError> {
        match self {
            Source::Local => Ok(Feed::Local(ArmFeed::open(label)?)),
            Source::Zenoh(z) => Ok(Feed::Zenoh(z.open(label)?)),
        }
    }

    /// The view of the arm labelled `label`, before anything was received.
    pub fn view(&self, label: &str) -> ArmView {
        match label.split_once('/') {
            Some((host, arm)) if matches!(self, Source::Zenoh(_)) => {
                let mut v = ArmView::new(arm);
                v.host = Some(host.to_string());
                v
            }
            _ => ArmView::new(label),
        }
    }

    /// Takes what the source shares between its arms (a bridge's status and summaries);
    /// call before the feeds' drains.
    pub fn drain(&mut self) {
        if let Source::Zenoh(z) = self {
            z.drain();
        }
    }

    /// What the control keys can do.
    pub fn control(&self) -> Control {
        match self {
            Source::Local => Control::Local,
            Source::Zenoh(_) => {
                Control::Disabled("remote view: control across hosts is not enabled")
            }
        }
    }
}

impl Feed {
    /// Takes every frame waiting into `view`; returns the telemetry frames taken (after
    /// [`Source::drain`], for a remote arm's status).
    pub fn drain(&mut self, view: &mut ArmView) -> u64 {
        match self {
            Feed::Local(f) => f.drain(view),
            Feed::Zenoh(f) => f.drain(view),
        }
    }
}
