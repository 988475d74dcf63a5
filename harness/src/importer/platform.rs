//! The platforms of FMI 2.0's `binaries/<folder>/` layout (and their FMI 3.0 `binaries/<tuple>/`
//! names): which binary the importer loads on this host, and which ones the packer builds
//! (`crate::package`).

/// A platform: its FMI 2.0 `binaries/<folder>/` and FMI 3.0 `binaries/<tuple>/` names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Platform {
    Linux64,
    Win64,
    Darwin64,
}

/// Every platform `caev pack` can build, in archive order.
pub const ALL: [Platform; 3] = [Platform::Linux64, Platform::Win64, Platform::Darwin64];

impl Platform {
    /// The folder name under `binaries/`.
    pub fn folder(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
            Platform::Darwin64 => "darwin64",
        }
    }

    /// The folder name under `binaries/` in an FMI 3.0 archive (the standard's platform tuple).
    pub fn tuple(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-linux",
            Platform::Win64 => "x86_64-windows",
            Platform::Darwin64 => "x86_64-darwin",
        }
    }

    /// The shared-library file suffix, with its dot.
    pub fn suffix(self) -> &'static str {
        match self {
            Platform::Linux64 => ".so",
            Platform::Win64 => ".dll",
            Platform::Darwin64 => ".dylib",
        }
    }

    /// The platform this program runs on, if it is one of the three.
    pub fn host() -> Option<Platform> {
        match (std::env::consts::OS, std::env::consts::ARCH) {
            ("linux", "x86_64") => Some(Platform::Linux64),
            ("windows", "x86_64") => Some(Platform::Win64),
            ("macos", "x86_64") => Some(Platform::Darwin64),
            _ => None,
        }
    }
}

impl std::fmt::Display for Platform {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.folder())
    }
}
