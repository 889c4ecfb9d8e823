//! What a call returns: the fmi2Status values, and a failure with the
//! message that goes to the importer's logger.

use super::state_machine::{Function, InterfaceType};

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
    /// The failure of a model's part of the call `f`, with the function's
    /// name in front (models word their failures without it).
    #[cold]
    pub(crate) fn in_call(mut self, f: Function) -> Self {
        self.message = format!("{}: {}", f.name(), self.message);
        self
    }

    /// The status `f` returns for this failure: fmi2Discard only where the
    /// standard lets `f` return it (FMI 2.0.4 section 2.1.3: a result
    /// outside the model's domain in Model Exchange's fmi2GetReal,
    /// fmi2GetDerivatives and fmi2GetEventIndicators, and a step that could
    /// not be taken in fmi2DoStep); elsewhere a model's Discard is a warning, with every
    /// value written.
    #[cold]
    pub fn as_returned_by(mut self, f: Function, interface: InterfaceType) -> Self {
        if self.status == Status::Discard {
            let may_discard = match f {
                Function::GetReal | Function::GetDerivatives | Function::GetEventIndicators => {
                    interface == InterfaceType::ModelExchange
                }
                Function::DoStep => true,
                _ => false,
            };
            if !may_discard {
                self.status = Status::Warning;
            }
        }
        self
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
