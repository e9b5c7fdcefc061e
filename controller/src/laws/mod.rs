//! Control laws: plain `step` code (no IPC, no clock, no allocation) behind one seam, the
//! [`ControlLaw`] trait (`law.rs`). Laws live by what they do, grouped per paper
//! (`p002_workspace`, `p001_computed_torque`, `p000_guided`) or on their own (`hold`), each
//! with its settings table and its validation beside it. The registry below is the one place
//! that names them: `controller.law` → constructor (`registry.rs` builds and checks).

mod law;
pub mod registry;
pub mod tracking;

pub use law::{
    Command, ControlLaw, Demand, DemandKind, LawContext, LawError, Measurement, StopPolicy,
};
pub use registry::{build, Constructor};
pub use tracking::{LawInput, LawOutput, Tracker, Tracking};

/// Declares the law modules and the table of law names: one line per module.
macro_rules! registry {
    ($( $module:ident : { $( $name:literal => $make:ident ),* $(,)? } ),* $(,)?) => {
        $( pub mod $module; )*
        /// Every law a scenario can name: (`controller.law`, constructor).
        pub const LAWS: &[(&str, Constructor)] = &[ $( $( ($name, $module::$make), )* )* ];
    };
}

registry! {
    p002_workspace: { "method1" => method1, "method2" => method2, "method3" => method3 },
    p001_computed_torque: { "ct_pid" => ct_pid, "ct_pd_matsuoka" => ct_pd_matsuoka },
    p000_guided: { "reedman_guided" => reedman_guided },
    hold: { "hold" => hold },
}
