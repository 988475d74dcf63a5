//! The platforms an FMU binary is built for (their Rust targets; the platforms themselves are
//! the importer's, [`crate::importer::platform`]), and the check every packed binary passes.
//!
//! A binary is shipped only when its export table holds all 34 FMI 2.0 and all 75 FMI 3.0
//! functions (the one binary serves both archives; where the linker honours rustc's export
//! list, nothing else) and it loads nothing but the operating system's own libraries — so an
//! importer on a bare machine can load it.

pub use crate::importer::platform::{Platform, ALL};
use crate::importer::REQUIRED_SYMBOLS;
use goblin::Object;
use secure_caev::fmi3::EXPORTED as FMI3_SYMBOLS;

/// Shared libraries a Linux binary may need: glibc's own.
const LINUX_SYSTEM: [&str; 7] = [
    "libc.so.6",
    "libm.so.6",
    "libgcc_s.so.1",
    "libpthread.so.0",
    "libdl.so.2",
    "librt.so.1",
    "ld-linux-x86-64.so.2",
];
/// DLLs a Windows binary may need: those every Windows 10+ installation has.
const WINDOWS_SYSTEM: [&str; 8] = [
    "kernel32.dll",
    "ntdll.dll",
    "msvcrt.dll",
    "userenv.dll",
    "ws2_32.dll",
    "bcryptprimitives.dll",
    "advapi32.dll",
    "bcrypt.dll",
];

impl Platform {
    /// The Rust target triple it is built for.
    pub fn triple(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-unknown-linux-gnu",
            Platform::Win64 => "x86_64-pc-windows-gnu",
            Platform::Darwin64 => "x86_64-apple-darwin",
        }
    }

    /// The platform named by its folder (`linux64`, `win64`, `darwin64`).
    pub fn from_folder(name: &str) -> Result<Platform, PlatformError> {
        ALL.into_iter().find(|p| p.folder() == name).ok_or_else(|| PlatformError::Unknown(name.to_string()))
    }
}

/// Why a platform name or a binary was refused; `what` names the binary.
#[derive(Debug, thiserror::Error)]
pub enum PlatformError {
    #[error("unknown platform `{0}`; allowed: linux64, win64, darwin64 (or `auto`)")]
    Unknown(String),
    #[error("{what}: not an executable object file")]
    NotObject { what: String, source: goblin::error::Error },
    #[error("{what}: unreadable Mach-O export trie")]
    ExportTrie { what: String, source: goblin::error::Error },
    #[error("{what}: not a 64-bit x86-64 {format} binary for {platform}")]
    WrongFormat { what: String, format: &'static str, platform: Platform },
    #[error("{what}: does not export {} of the {expected} FMI functions (34 fmi2, 75 fmi3): {}", missing.len(), missing.join(", "))]
    MissingExports { what: String, missing: Vec<&'static str>, expected: usize },
    #[error("{what}: depends on libraries that are not part of {system}: {}", libraries.join(", "))]
    ForeignLibraries { what: String, system: &'static str, libraries: Vec<String> },
}

/// What the check found in one binary.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BinaryReport {
    /// The fmi2 functions exported (all 34 when the check passed).
    pub fmi2_exports: usize,
    /// The fmi3 functions exported (all 75 when the check passed).
    pub fmi3_exports: usize,
    /// Exported symbols that are not FMI functions.
    pub other_exports: usize,
    /// The libraries it loads, as the binary names them.
    pub dependencies: Vec<String>,
}

fn is_system(platform: Platform, lib: &str) -> bool {
    match platform {
        Platform::Linux64 => LINUX_SYSTEM.contains(&lib),
        Platform::Win64 => {
            let l = lib.to_ascii_lowercase();
            // API sets (api-ms-win-*) are the system's own forwarders.
            l.starts_with("api-ms-win-") || WINDOWS_SYSTEM.contains(&l.as_str())
        }
        Platform::Darwin64 => lib.starts_with("/usr/lib/") || lib.starts_with("/System/Library/"),
    }
}

/// Check a binary built for `platform`: the right object format, all 34 fmi2 and 75 fmi3
/// exports, and only system libraries as dependencies. `what` names it in every message.
pub fn check_binary(platform: Platform, bytes: &[u8], what: &str) -> Result<BinaryReport, PlatformError> {
    let object =
        Object::parse(bytes).map_err(|source| PlatformError::NotObject { what: what.to_string(), source })?;
    let (exports, dependencies): (Vec<String>, Vec<String>) = match (platform, object) {
        (Platform::Linux64, Object::Elf(elf)) if elf.is_64 => {
            let exports = elf
                .dynsyms
                .iter()
                .filter(|s| s.st_shndx != 0 && s.st_bind() != goblin::elf::sym::STB_LOCAL)
                .filter_map(|s| elf.dynstrtab.get_at(s.st_name).map(str::to_string))
                .filter(|n| !n.is_empty())
                .collect();
            (exports, elf.libraries.iter().map(|l| l.to_string()).collect())
        }
        (Platform::Win64, Object::PE(pe)) if pe.is_64 => (
            pe.exports.iter().filter_map(|e| e.name.map(str::to_string)).collect(),
            pe.libraries.iter().map(|l| l.to_string()).collect(),
        ),
        (Platform::Darwin64, Object::Mach(goblin::mach::Mach::Binary(m)))
            if m.is_64 && m.header.cputype == goblin::mach::cputype::CPU_TYPE_X86_64 =>
        {
            let exports =
                m.exports().map_err(|source| PlatformError::ExportTrie { what: what.to_string(), source })?;
            // Mach-O prefixes C symbols with `_`; `libs[0]` is goblin's name for the binary itself.
            (
                exports
                    .into_iter()
                    .map(|e| e.name.strip_prefix('_').unwrap_or(&e.name).to_string())
                    .collect(),
                m.libs.iter().skip(1).map(|l| l.to_string()).collect(),
            )
        }
        (p, _) => {
            return Err(PlatformError::WrongFormat {
                what: what.to_string(),
                format: format_name(p),
                platform: p,
            })
        }
    };
    let required = || REQUIRED_SYMBOLS.iter().chain(FMI3_SYMBOLS.iter()).copied();
    let missing: Vec<&'static str> = required().filter(|s| !exports.iter().any(|e| e == s)).collect();
    if !missing.is_empty() {
        let expected = required().count();
        return Err(PlatformError::MissingExports { what: what.to_string(), missing, expected });
    }
    let foreign: Vec<String> = dependencies.iter().filter(|l| !is_system(platform, l)).cloned().collect();
    if !foreign.is_empty() {
        return Err(PlatformError::ForeignLibraries {
            what: what.to_string(),
            system: system_name(platform),
            libraries: foreign,
        });
    }
    let fmi2_exports = exports.iter().filter(|e| REQUIRED_SYMBOLS.contains(&e.as_str())).count();
    let fmi3_exports = exports.iter().filter(|e| FMI3_SYMBOLS.contains(&e.as_str())).count();
    Ok(BinaryReport {
        fmi2_exports,
        fmi3_exports,
        other_exports: exports.len() - fmi2_exports - fmi3_exports,
        dependencies,
    })
}

fn format_name(p: Platform) -> &'static str {
    match p {
        Platform::Linux64 => "ELF",
        Platform::Win64 => "PE",
        Platform::Darwin64 => "Mach-O",
    }
}

fn system_name(p: Platform) -> &'static str {
    match p {
        Platform::Linux64 => "glibc",
        Platform::Win64 => "Windows",
        Platform::Darwin64 => "macOS (/usr/lib, /System/Library)",
    }
}
