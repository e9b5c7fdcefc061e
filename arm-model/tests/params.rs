//! Parameter-file tests: one per kind of bad input (each message must name the file and
//! the field), plus the canonical TOML round trip and agreement with plain serde.

mod common;

use std::path::Path;

use arm_model::{ArmParams, ParamError};

const ORIGIN: &str = "microbox.toml";

const GOOD: &str = r#"
name = "microbox"
gravity = 0.0
[[link]]
length = 0.12
mass = 0.1
com = 0.12
inertia = 0.0
damping = 0.005
[[link]]
length = 0.12
mass = 0.1
com = 0.12
inertia = 0.0
damping = 0.005
"#;

/// GOOD with the `n`-th occurrence (0-based) of `key = ...` replaced by `key = value`.
fn with(key: &str, n: usize, value: &str) -> String {
    let mut seen = 0;
    GOOD.lines()
        .map(|line| {
            if line.starts_with(&format!("{key} =")) {
                seen += 1;
                if seen == n + 1 {
                    return format!("{key} = {value}");
                }
            }
            line.to_string()
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// GOOD without the `n`-th occurrence of `key`.
fn without(key: &str, n: usize) -> String {
    let mut seen = 0;
    GOOD.lines()
        .filter(|line| {
            if line.starts_with(&format!("{key} =")) {
                seen += 1;
                return seen != n + 1;
            }
            true
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Parse `text`, expect an error, check that its message names the file and every `needle`.
fn expect_error(text: &str, needles: &[&str]) -> ParamError {
    let err = match ArmParams::from_toml_str(text, ORIGIN) {
        Ok(p) => panic!("accepted bad input, got {p:?}\n{text}"),
        Err(e) => e,
    };
    let msg = err.to_string();
    assert!(
        msg.starts_with("microbox.toml: "),
        "message does not name the file: {msg}"
    );
    for needle in needles {
        assert!(msg.contains(needle), "message {msg:?} lacks {needle:?}");
    }
    err
}

#[test]
fn good_file_parses() {
    let p = ArmParams::from_toml_str(GOOD, ORIGIN).expect("valid");
    assert_eq!(p, common::microbox_params(0.005));
}

#[test]
fn integer_literals_are_accepted_as_numbers() {
    let p = ArmParams::from_toml_str(&with("gravity", 0, "10"), ORIGIN).expect("valid");
    assert_eq!(p.gravity, 10.0);
}

#[test]
fn unreadable_file() {
    let path = Path::new("/nonexistent/dir/microbox.toml");
    let err = ArmParams::load(path).expect_err("missing file");
    assert!(matches!(err, ParamError::Read { .. }));
    let msg = err.to_string();
    assert!(
        msg.starts_with("/nonexistent/dir/microbox.toml: cannot read"),
        "{msg}"
    );
}

#[test]
fn toml_syntax_error_keeps_line_and_column() {
    let err = expect_error(&with("mass", 1, "0.1 kg"), &["not valid TOML", "line 12"]);
    assert!(matches!(err, ParamError::Syntax { .. }));
    assert!(err.to_string().contains("column"), "{err}");
}

#[test]
fn unknown_key_at_top_level() {
    let text = format!("colour = \"red\"\n{GOOD}");
    let err = expect_error(&text, &["colour", "unknown key", "name, gravity, link"]);
    assert!(matches!(err, ParamError::UnknownKey { .. }));
}

#[test]
fn unknown_key_in_a_link() {
    let text = GOOD.replace(
        "damping = 0.005\n[[link]]",
        "damping = 0.005\nfriction = 1.0\n[[link]]",
    );
    let err = expect_error(
        &text,
        &[
            "link[0].friction",
            "unknown key",
            "length, mass, com, inertia, damping",
        ],
    );
    assert!(matches!(err, ParamError::UnknownKey { .. }));
}

#[test]
fn missing_key_in_a_link() {
    let err = expect_error(&without("inertia", 1), &["link[1].inertia", "missing key"]);
    assert!(matches!(err, ParamError::MissingKey { .. }));
}

#[test]
fn missing_top_level_key() {
    let err = expect_error(&without("gravity", 0), &["gravity", "missing key"]);
    assert!(matches!(err, ParamError::MissingKey { .. }));
    let err = expect_error(&without("name", 0), &["name", "missing key"]);
    assert!(matches!(err, ParamError::MissingKey { .. }));
}

#[test]
fn wrong_type() {
    let err = expect_error(
        &with("mass", 0, "\"heavy\""),
        &["link[0].mass", "string", "number"],
    );
    assert!(matches!(err, ParamError::WrongType { .. }));
    let err = expect_error(&with("name", 0, "7"), &["name", "integer", "string"]);
    assert!(matches!(err, ParamError::WrongType { .. }));
}

#[test]
fn wrong_number_of_links() {
    let one = GOOD
        .rsplit_once("[[link]]")
        .expect("two links in GOOD")
        .0
        .to_string();
    let err = expect_error(&one, &["link", "1 [[link]]", "exactly 2"]);
    assert!(matches!(err, ParamError::LinkCount { count: 1, .. }));
    let three = format!(
        "{GOOD}[[link]]\nlength = 0.1\nmass = 0.1\ncom = 0.05\ninertia = 0.0\ndamping = 0.0\n"
    );
    expect_error(&three, &["3 [[link]]", "exactly 2"]);
    let none = format!("{}\n", GOOD.split("[[link]]").next().expect("header"));
    expect_error(&none, &["link", "missing key"]);
    // validate() on an in-memory value with the wrong count.
    let mut p = common::microbox_params(0.0);
    p.link.pop();
    let err = p.validate(ORIGIN).expect_err("one link");
    assert!(err.to_string().contains("exactly 2"), "{err}");
}

#[test]
fn nan_and_infinity() {
    expect_error(
        &with("mass", 1, "nan"),
        &["link[1].mass = NaN", "finite number > 0 kg"],
    );
    expect_error(
        &with("length", 0, "inf"),
        &["link[0].length = inf", "finite number > 0 m"],
    );
    expect_error(
        &with("damping", 1, "-inf"),
        &["link[1].damping = -inf", "finite"],
    );
    expect_error(
        &with("inertia", 0, "nan"),
        &["link[0].inertia = NaN", "finite"],
    );
}

#[test]
fn length_must_be_positive() {
    expect_error(&with("length", 1, "0.0"), &["link[1].length = 0", "> 0 m"]);
    expect_error(
        &with("length", 0, "-0.12"),
        &["link[0].length = -0.12", "> 0 m"],
    );
}

#[test]
fn mass_must_be_positive() {
    let err = expect_error(&with("mass", 0, "-1"), &[]);
    assert_eq!(
        err.to_string(),
        "microbox.toml: link[0].mass = -1: must be a finite number > 0 kg"
    );
    expect_error(&with("mass", 1, "0"), &["link[1].mass = 0", "> 0 kg"]);
}

#[test]
fn com_must_lie_on_the_link() {
    expect_error(
        &with("com", 0, "-0.01"),
        &["link[0].com = -0.01", "[0, link[0].length = 0.12] m"],
    );
    expect_error(
        &with("com", 1, "0.13"),
        &["link[1].com = 0.13", "[0, link[1].length = 0.12] m"],
    );
}

#[test]
fn inertia_must_not_be_negative() {
    expect_error(
        &with("inertia", 1, "-0.001"),
        &["link[1].inertia = -0.001", ">= 0 kg m^2"],
    );
}

#[test]
fn link_without_inertia_about_its_joint_is_rejected() {
    // com = 0 and inertia = 0: no inertia about the joint, M would be singular.
    expect_error(&with("com", 1, "0.0"), &["link[1].inertia = 0", "singular"]);
}

#[test]
fn damping_must_not_be_negative() {
    expect_error(
        &with("damping", 0, "-0.005"),
        &["link[0].damping = -0.005", ">= 0 N m s/rad"],
    );
}

#[test]
fn gravity_must_be_finite_and_not_negative() {
    expect_error(
        &with("gravity", 0, "-9.81"),
        &["gravity = -9.81", ">= 0 m/s^2"],
    );
    expect_error(&with("gravity", 0, "nan"), &["gravity = NaN", "finite"]);
    expect_error(&with("gravity", 0, "inf"), &["gravity = inf", "finite"]);
}

#[test]
fn name_must_not_be_empty() {
    let err = expect_error(&with("name", 0, "\"\""), &["name", "non-empty"]);
    assert!(matches!(err, ParamError::EmptyName { .. }));
    expect_error(&with("name", 0, "\"   \""), &["name", "non-empty"]);
}

#[test]
fn canonical_toml_round_trips_exactly() {
    let mut rng = common::Rng::new(40);
    for _ in 0..200 {
        let l1 = rng.uniform(0.01, 2.0);
        let l2 = rng.uniform(0.01, 2.0);
        let p = ArmParams {
            name: "odd \"name\" \\ with escapes".into(),
            gravity: rng.uniform(0.0, 20.0),
            link: vec![
                common::link(
                    l1,
                    rng.uniform(1e-3, 10.0),
                    rng.uniform(0.0, l1),
                    rng.uniform(1e-9, 1.0),
                    rng.uniform(0.0, 1.0),
                ),
                common::link(l2, rng.uniform(1e-3, 10.0), rng.uniform(0.0, l2), 1e-7, 0.0),
            ],
        };
        let text = p.to_toml_string();
        let back =
            ArmParams::from_toml_str(&text, "roundtrip.toml").expect("canonical form parses");
        assert_eq!(back, p, "\n{text}");
        assert_eq!(back.to_toml_string(), text);
    }
}

#[test]
fn plain_serde_reads_the_same_value() {
    // Other crates may embed ArmParams in their own files via serde.
    let via_serde: ArmParams = toml::from_str(GOOD).expect("serde parses the good file");
    assert_eq!(
        via_serde,
        ArmParams::from_toml_str(GOOD, ORIGIN).expect("valid")
    );
    let typo = GOOD.replace("mass = 0.1\ncom", "mas = 0.1\ncom");
    assert!(
        toml::from_str::<ArmParams>(&typo).is_err(),
        "deny_unknown_fields"
    );
}
