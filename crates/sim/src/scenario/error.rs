//! The error of a scenario that could not be loaded: the first stage's, so that every stage
//! (the file's schema, the validated spec, the run) can name a field with it.

use std::fmt;

/// A scenario file that could not be read, naming the file, the field and the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The file (or name) the scenario came from.
    pub source: String,
    /// The field, as a dotted path (`gains.k`), or empty for a syntax error.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.source, self.message)
        } else {
            write!(f, "{}: `{}`: {}", self.source, self.field, self.message)
        }
    }
}

impl std::error::Error for ScenarioError {}
