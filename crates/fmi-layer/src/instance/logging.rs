//! Logging: the standard log categories, the importer's logger, and the
//! trace of every call (category logAll).

use super::{Failure, Instance, Status};
use crate::model::Model;

/// The receiver of log messages: (status, category, message).
pub type Logger = Box<dyn FnMut(Status, &str, &str) + Send>;

/// The log categories this FMU emits (standard FMI 2.0 names).
pub const LOG_CATEGORIES: [(&str, &str); 5] = [
    ("logStatusWarning", "Calls that return fmi2Warning"),
    (
        "logStatusDiscard",
        "Calls that return fmi2Discard (a result outside the model's domain)",
    ),
    (
        "logStatusError",
        "Calls that return fmi2Error (illegal call sequence, bad argument or value)",
    ),
    (
        "logStatusFatal",
        "Calls that return fmi2Fatal (an internal fault)",
    ),
    ("logAll", "Every FMI call, with its arguments"),
];
pub(super) const LOG_ALL: usize = 4;

fn category_of(status: Status) -> usize {
    match status {
        Status::Warning => 0,
        Status::Discard => 1,
        Status::Error => 2,
        Status::Fatal => 3,
        Status::Ok => LOG_ALL,
    }
}

impl<M: Model> Instance<M> {
    /// Sends a message to the importer's logger if its category is enabled.
    pub fn log(&mut self, status: Status, message: &str) {
        let category = category_of(status);
        if self.categories[category] {
            (self.logger)(status, LOG_CATEGORIES[category].0, message);
        }
    }

    /// True when `logAll` messages are wanted (so that callers format them only then).
    pub fn tracing(&self) -> bool {
        self.logging_on && self.categories[LOG_ALL]
    }

    /// Logs a call trace (category logAll).
    pub fn trace(&mut self, message: &str) {
        if self.tracing() {
            (self.logger)(Status::Ok, LOG_CATEGORIES[LOG_ALL].0, message);
        }
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> super::CallResult {
        let mut indices = Vec::with_capacity(categories.len());
        for name in categories {
            match LOG_CATEGORIES.iter().position(|(c, _)| c == name) {
                Some(i) => indices.push(i),
                None => {
                    return Err(Failure::error(format!(
                        "fmi2SetDebugLogging: unknown log category {name:?}; the categories are {}",
                        LOG_CATEGORIES.map(|c| c.0).join(", ")
                    )));
                }
            }
        }
        self.logging_on = on;
        if indices.is_empty() {
            self.categories = [on; LOG_CATEGORIES.len()];
        } else {
            for i in indices {
                self.categories[i] = on;
            }
        }
        Ok(Status::Ok)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_failing_status_has_its_own_category() {
        let categories = [
            Status::Warning,
            Status::Discard,
            Status::Error,
            Status::Fatal,
        ]
        .map(|s| LOG_CATEGORIES[category_of(s)].0);
        assert_eq!(
            categories,
            [
                "logStatusWarning",
                "logStatusDiscard",
                "logStatusError",
                "logStatusFatal"
            ]
        );
        assert_eq!(LOG_CATEGORIES[category_of(Status::Ok)].0, "logAll");
    }
}
