//! The scenario and arm files shipped in `scenarios/`, embedded into every binary.

/// Name of the scenario `armloop run` uses without `--scenario`.
pub const DEFAULT_SCENARIO: &str = "default";

/// (name, TOML text) of every shipped scenario.
pub const BUILTIN_SCENARIOS: &[(&str, &str)] = &[
    ("default", include_str!("../default.toml")),
    ("microbox-method1", include_str!("../microbox-method1.toml")),
    ("microbox-method2", include_str!("../microbox-method2.toml")),
    ("microbox-method3", include_str!("../microbox-method3.toml")),
    ("microbox-steps", include_str!("../microbox-steps.toml")),
    (
        "microbox-wob-literal-frictionless",
        include_str!("../microbox-wob-literal-frictionless.toml"),
    ),
    ("suresh-pid", include_str!("../suresh-pid.toml")),
    (
        "suresh-pid-nominal",
        include_str!("../suresh-pid-nominal.toml"),
    ),
    ("suresh-matsuoka", include_str!("../suresh-matsuoka.toml")),
    ("reedman-pointer", include_str!("../reedman-pointer.toml")),
    ("reedman-tangent", include_str!("../reedman-tangent.toml")),
    (
        "reedman-single-worm",
        include_str!("../reedman-single-worm.toml"),
    ),
];

/// (name, TOML text) of every shipped arm preset (`arm = "builtin:<name>"`).
pub const BUILTIN_ARMS: &[(&str, &str)] = &[
    ("microbox", include_str!("../arms/microbox.toml")),
    ("suresh", include_str!("../arms/suresh.toml")),
    ("reedman", include_str!("../arms/reedman.toml")),
];

/// The TOML text of a shipped scenario.
pub fn builtin_scenario(name: &str) -> Option<&'static str> {
    BUILTIN_SCENARIOS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
}

/// The TOML text of a shipped arm preset.
pub fn builtin_arm(name: &str) -> Option<&'static str> {
    BUILTIN_ARMS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
}
