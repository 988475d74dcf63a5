//! What both FMI versions share about a call's outcome: the status codes (`fmi2Status` and
//! `fmi3Status` agree on OK … Fatal) and which version's ABI an instance was created through.

/// The status of a call. FMI 2.0 and 3.0 give OK, Warning, Discard, Error and Fatal the same
/// codes 0 … 4; `Pending` (5) exists in FMI 2.0 only and is never returned by this FMU.
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

impl Status {
    /// The C spelling in `version`'s API (`fmi2OK`, `fmi3Discard`), for log messages.
    pub fn name(self, version: Version) -> String {
        let s = match self {
            Status::Ok => "OK",
            Status::Warning => "Warning",
            Status::Discard => "Discard",
            Status::Error => "Error",
            Status::Fatal => "Fatal",
            Status::Pending => "Pending",
        };
        format!("{}{s}", version.prefix())
    }
}

/// The FMI version whose ABI an instance was created through: its functions' prefix, how it
/// logs, and what its FMU states may be restored into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Version {
    Fmi2,
    Fmi3,
}

impl Version {
    /// The functions' prefix (`fmi2`, `fmi3`).
    pub fn prefix(self) -> &'static str {
        match self {
            Version::Fmi2 => "fmi2",
            Version::Fmi3 => "fmi3",
        }
    }
    /// The version as `modelDescription.xml` and `fmiXGetVersion` spell it.
    pub fn text(self) -> &'static str {
        match self {
            Version::Fmi2 => "2.0",
            Version::Fmi3 => "3.0",
        }
    }
    /// The major version (its code in a serialized FMU state).
    pub fn major(self) -> u8 {
        match self {
            Version::Fmi2 => 2,
            Version::Fmi3 => 3,
        }
    }
    pub fn from_major(m: u8) -> Option<Version> {
        match m {
            2 => Some(Version::Fmi2),
            3 => Some(Version::Fmi3),
            _ => None,
        }
    }
    /// The function `func` (without prefix) in this version: `fmi3DoStep`.
    pub fn func(self, func: &str) -> String {
        format!("{}{func}", self.prefix())
    }
}

impl std::fmt::Display for Version {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FMI {}", self.text())
    }
}
