//! The root gate of this crate's tests (`cfg(armloop_root)`, set by `build.rs`) matches the
//! user running them, so a root-only test is never ignored for root nor run for a normal user
//! because the build was made by someone else.

#[test]
fn root_only_tests_are_gated_for_the_user_running_them() {
    if let Err(e) = armloop_testenv::root::check_gate(cfg!(armloop_root)) {
        panic!("{e}");
    }
}
