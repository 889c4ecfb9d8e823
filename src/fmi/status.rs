//! What a call returns: the fmi2Status values, and a failure with the
//! message that goes to the importer's logger.

/// fmi2Status values. `Pending` is never returned: steps are synchronous.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

/// A call that did not simply succeed: the status to return and the
/// message to log (a `Warning` is a success with something to say).
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    pub status: Status,
    pub message: String,
}

impl Failure {
    pub fn error(message: impl Into<String>) -> Self {
        Failure {
            status: Status::Error,
            message: message.into(),
        }
    }
    pub fn discard(message: impl Into<String>) -> Self {
        Failure {
            status: Status::Discard,
            message: message.into(),
        }
    }
    /// Not a failure of the call: its values are written, with a warning.
    pub fn warning(message: impl Into<String>) -> Self {
        Failure {
            status: Status::Warning,
            message: message.into(),
        }
    }
}

/// The result of a call: `Ok(Status::Ok)` or a failure.
pub type CallResult<T = Status> = Result<T, Failure>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statuses_have_the_standard_codes() {
        let codes = [
            Status::Ok,
            Status::Warning,
            Status::Discard,
            Status::Error,
            Status::Fatal,
        ]
        .map(|s| s as i32);
        assert_eq!(codes, [0, 1, 2, 3, 4]);
        assert_eq!(Failure::warning("w").status, Status::Warning);
        assert_eq!(Failure::discard("d").status, Status::Discard);
        assert_eq!(Failure::error("e").status, Status::Error);
    }
}
