//! Sets `cfg(armloop_root)` when built as root: root-only tests are `ignored` for a normal
//! user (see `armloop_testenv::root`).

fn main() {
    armloop_testenv::root::emit_build_cfg();
}
