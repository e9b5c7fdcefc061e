//! The crate's error types: `ParamError` (arm parameter files) and `IkError` (inverse kinematics).
//!
//! Every `ParamError` message starts with the file it came from (`origin`), names the field
//! (e.g. `link[1].mass`) and says what is allowed, so a user can fix the file from the message alone.

/// What is wrong with an arm parameter file (or an in-memory [`crate::ArmParams`]).
#[derive(Debug, thiserror::Error)]
pub enum ParamError {
    /// The file could not be read at all.
    #[error("{origin}: cannot read the arm parameter file: {source}")]
    Read {
        origin: String,
        #[source]
        source: std::io::Error,
    },
    /// The text is not valid TOML; `message` is toml's own (with line and column).
    #[error("{origin}: not valid TOML: {message}")]
    Syntax { origin: String, message: String },
    /// A key that the arm format does not have (a typo, or a field of another format).
    #[error("{origin}: {field}: unknown key; the keys allowed here are {allowed}")]
    UnknownKey {
        origin: String,
        field: String,
        allowed: &'static str,
    },
    /// A required key is absent.
    #[error("{origin}: {field}: missing key; it is required ({expected})")]
    MissingKey {
        origin: String,
        field: String,
        expected: &'static str,
    },
    /// A key holds a value of the wrong TOML type (e.g. a string where a number belongs).
    #[error("{origin}: {field}: is a TOML {found}; expected {expected}")]
    WrongType {
        origin: String,
        field: String,
        found: &'static str,
        expected: &'static str,
    },
    /// Not exactly two `[[link]]` tables.
    #[error(
        "{origin}: link: {count} [[link]] table(s) given; exactly 2 are allowed \
         (the shoulder link first, then the elbow link)"
    )]
    LinkCount { origin: String, count: usize },
    /// A number outside its allowed range (this includes NaN and infinities).
    #[error("{origin}: {field} = {value}: must be {allowed}")]
    OutOfRange {
        origin: String,
        field: String,
        value: f64,
        allowed: String,
    },
    /// `name` is empty (or only whitespace).
    #[error(
        "{origin}: name = {value:?}: must be a non-empty string (the arm's name, e.g. \"suresh\")"
    )]
    EmptyName { origin: String, value: String },
}

/// Why [`crate::Arm::inverse`] found no joint angles.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The point lies outside the reach annulus `r_min <= r <= r_max` (SEEDS-SPEC §0.3).
    #[error(
        "IK target ({x}, {y}) m is unreachable: its distance from the base is r = {r} m, \
         the arm reaches only {r_min} m <= r <= {r_max} m"
    )]
    Unreachable {
        x: f64,
        y: f64,
        r: f64,
        r_min: f64,
        r_max: f64,
    },
    /// A coordinate of the target is NaN or infinite.
    #[error("IK target has a NaN or infinite coordinate")]
    NonFinite,
}
