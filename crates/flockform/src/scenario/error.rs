//! Typed errors for scenario loading, with every problem's place in the file.

pub use crate::params::Problem;
use std::fmt;
use std::path::PathBuf;

/// Why a scenario could not be loaded or built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{}: cannot read the scenario file: {}\n  hint: check the path; `flockform scenarios` lists the built-in scenarios", path.display(), io_words(source))]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The name is neither a file nor a built-in scenario.
    #[error(
        "{name}: no such file and no built-in scenario of that name\n  hint: built-ins are: {available}"
    )]
    UnknownBuiltin { name: String, available: String },
    /// A generator parameter that does not exist.
    #[error(
        "{scenario}: unknown parameter `{name}`\n  hint: valid parameters are: {valid}; `flockform scenarios` documents them"
    )]
    UnknownParam {
        scenario: String,
        name: String,
        valid: String,
    },
    /// A generator parameter with a value that is not valid.
    #[error(
        "{scenario}: bad value `{value}` for parameter `{name}`: {reason}\n  hint: `flockform scenarios` lists every parameter with its unit, default and range, and the rules between parameters"
    )]
    BadParam {
        scenario: String,
        name: String,
        value: String,
        reason: String,
    },
    /// A ROS map's YAML file given where a scenario belongs.
    #[error(
        "{path}: this is a map's YAML file (by its extension), not a scenario (TOML)\n  hint: run on the map with `--map {path} --start X,Y --goal X,Y`, name it in a scenario's `[world] map = \"{path}\"`, or see it with `flockform map {path}`"
    )]
    MapNotScenario { path: String },
    /// Overrides that cannot apply to the scenario (a start or goal for a
    /// scenario with `[[groups]]`): `LABEL: MESSAGE`.
    #[error("{label}: {message}")]
    Overrides { label: String, message: String },
    /// The file has problems (syntax, schema or meaning), all listed.
    #[error("{}", render_problems(file, problems))]
    Invalid {
        file: String,
        problems: Vec<Problem>,
    },
}

/// Plain words for the I/O failures people meet.
fn io_words(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".into(),
        std::io::ErrorKind::PermissionDenied => "permission denied".into(),
        std::io::ErrorKind::InvalidData => {
            "the file is not UTF-8 text (is it a TOML scenario?)".into()
        }
        std::io::ErrorKind::IsADirectory => "this is a folder, not a file".into(),
        _ => e.to_string(),
    }
}

fn render_problems(file: &str, problems: &[Problem]) -> String {
    let mut s = String::new();
    let n = problems.len();
    for (i, p) in problems.iter().enumerate() {
        if i > 0 {
            s.push('\n');
        }
        match p.line {
            Some((l, c)) => s.push_str(&format!("{file}:{l}:{c}: ")),
            None => s.push_str(&format!("{file}: ")),
        }
        if !p.path.is_empty() {
            s.push_str(&format!("`{}`: ", p.path));
        }
        s.push_str(&p.message);
        if !p.hint.is_empty() {
            s.push_str(&format!("\n  hint: {}", p.hint));
        }
    }
    if n > 1 {
        s.push_str(&format!("\n{n} problems found"));
    }
    s
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {} ({})", self.path, self.message, self.hint)
    }
}

/// Something in a scenario that works but should change (a deprecated
/// key): shown as `FILE:LINE:COLUMN: warning: MESSAGE`.
#[derive(Clone, Debug, PartialEq)]
pub struct Warning {
    /// The scenario's label (file path, `builtin:NAME`).
    pub file: String,
    /// Dotted key path, e.g. `method.mdrrf.waypoints`.
    pub path: String,
    /// 1-based line and column of the key, when known.
    pub line: Option<(usize, usize)>,
    /// What to change.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some((l, c)) => write!(f, "{}:{l}:{c}: warning: {}", self.file, self.message),
            None => write!(f, "{}: warning: {}", self.file, self.message),
        }
    }
}
