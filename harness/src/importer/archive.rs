//! An FMU archive unpacked and checked: its model description, the platform binary loaded and
//! every FMI 2.0 function a co-simulation master may call resolved — before the first call into
//! the library. The unpacked folder is removed when the [`Fmu`] is dropped.

use super::description::{parse_description, Causality, Variable};
use super::fmi2::Api;
use super::platform::Platform;
use super::ImportError;
use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

/// An unpacked, checked FMU.
pub struct Fmu {
    /// The archive's path, used in every message.
    pub name: String,
    pub(super) api: Api,
    /// Keeps the functions of `api` valid; dropped before `dir` (field order).
    _lib: libloading::Library,
    /// The unpacked archive (removed on drop).
    pub(super) dir: TempDir,
    pub model_identifier: String,
    pub guid: String,
    pub variables: Vec<Variable>,
    /// The platform binary loaded, as its path in the archive (`binaries/linux64/SecureCaev.so`).
    pub binary: String,
    by_name: HashMap<String, usize>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("name", &self.name)
            .field("model_identifier", &self.model_identifier)
            .finish()
    }
}

/// A folder under the system temp dir, removed with everything in it on drop.
pub(super) struct TempDir(PathBuf);

impl TempDir {
    fn new(fmu: &str) -> Result<TempDir, ImportError> {
        use std::sync::atomic::{AtomicU64, Ordering};
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let k = NEXT.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("caev-fmu-{}-{k}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).map_err(|source| ImportError::Io { fmu: fmu.to_string(), source })?;
        Ok(TempDir(dir))
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn platform_folder() -> &'static str {
    Platform::host().map_or("unknown", Platform::folder)
}

impl Fmu {
    /// Unpack and check an FMU. Nothing in the binary is called here.
    pub fn open(path: impl AsRef<Path>) -> Result<Fmu, ImportError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let file =
            std::fs::File::open(path).map_err(|source| ImportError::Io { fmu: name.clone(), source })?;
        let archive = |message: String| ImportError::Archive { fmu: name.clone(), message };
        let mut zip = zip::ZipArchive::new(file).map_err(|e| archive(e.to_string()))?;
        // The model description first: version and interface before extraction.
        let mut xml = String::new();
        zip.by_name("modelDescription.xml")
            .map_err(|e| archive(format!("modelDescription.xml: {e}")))?
            .read_to_string(&mut xml)
            .map_err(|e| archive(format!("modelDescription.xml: {e}")))?;
        let md = parse_description(&xml)
            .map_err(|message| ImportError::ModelDescription { fmu: name.clone(), message })?;
        if md.version != "2.0" {
            return Err(ImportError::Version { fmu: name, found: md.version });
        }
        let model_identifier =
            md.cs_identifier.ok_or_else(|| ImportError::NoCoSimulation { fmu: name.clone() })?;
        let binaries: Vec<String> = zip
            .file_names()
            .filter(|n| n.starts_with("binaries/") && !n.ends_with('/'))
            .map(str::to_string)
            .collect();
        let lib_rel =
            format!("binaries/{}/{model_identifier}{}", platform_folder(), std::env::consts::DLL_SUFFIX);
        if !binaries.contains(&lib_rel) {
            return Err(ImportError::Platform {
                fmu: name,
                expected: lib_rel,
                found: if binaries.is_empty() { "no binaries at all".into() } else { binaries.join(", ") },
            });
        }
        let dir = TempDir::new(&name)?;
        zip.extract(&dir.0).map_err(|e| archive(format!("cannot unpack: {e}")))?;
        let lib_path = dir.0.join(&lib_rel);
        // SAFETY: loading runs the library's initialisers; an FMU binary is trusted to that
        // extent by every importer. No function of it is called here.
        let lib = unsafe { libloading::Library::new(&lib_path) }.map_err(|e| ImportError::Load {
            fmu: name.clone(),
            library: lib_rel.clone(),
            message: e.to_string(),
        })?;
        // SAFETY: the library is an FMI 2.0 binary by its model description; a symbol of an
        // FMI name is taken to have the FMI type (as every importer does).
        let api = unsafe { Api::resolve(&lib) }
            .map_err(|symbol| ImportError::MissingSymbol { fmu: name.clone(), symbol: symbol.to_string() })?;
        let binary = lib_rel.replace('\\', "/");
        let by_name = md.variables.iter().enumerate().map(|(k, v)| (v.name.clone(), k)).collect();
        Ok(Fmu {
            name,
            api,
            _lib: lib,
            dir,
            model_identifier,
            guid: md.guid,
            variables: md.variables,
            binary,
            by_name,
        })
    }

    /// The bytes of the platform binary loaded (for an identity of the model beyond its GUID:
    /// a rebuilt binary keeps the GUID when the interface is unchanged).
    pub fn binary_bytes(&self) -> Result<Vec<u8>, ImportError> {
        std::fs::read(self.dir.0.join(&self.binary))
            .map_err(|source| ImportError::Io { fmu: self.name.clone(), source })
    }

    /// A variable by name.
    pub fn variable(&self, name: &str) -> Result<&Variable, ImportError> {
        self.by_name
            .get(name)
            .map(|&k| &self.variables[k])
            .ok_or_else(|| ImportError::UnknownVariable { fmu: self.name.clone(), name: name.to_string() })
    }

    /// Names of all variables with the given causality.
    pub fn names_with(&self, causality: Causality) -> Vec<&str> {
        self.variables.iter().filter(|v| v.causality == causality).map(|v| v.name.as_str()).collect()
    }

    /// `file://` URI of the unpacked `resources` folder (fmi2Instantiate's resource location).
    pub(super) fn resource_uri(&self) -> String {
        let p = self.dir.0.join("resources");
        let mut uri = String::from("file://");
        for b in p.to_string_lossy().bytes() {
            if b.is_ascii_alphanumeric() || b"/-_.~".contains(&b) {
                uri.push(b as char);
            } else {
                uri.push_str(&format!("%{b:02X}"));
            }
        }
        uri
    }
}
