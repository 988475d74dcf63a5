//! SSP packages: the `.ssp` zip (`SystemStructure.ssd` at the root, FMUs under `resources/`),
//! written and opened; a bare `.ssd` opens with its sources relative to its folder.

use super::model::{Component, SspError, System};
use super::{io, zip_err, Result};
use std::collections::HashMap;
use std::io::{Read, Write};
use std::path::Path;

/// The name of the system description inside a package.
pub const SSD_NAME: &str = "SystemStructure.ssd";

/// Write a package: the description plus each `(path inside the package, file)`.
pub fn write_package(path: &Path, system: &System, resources: &[(String, &Path)]) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io(format!("{}: cannot create", dir.display())))?;
    }
    let file = std::fs::File::create(path).map_err(io(format!("{}: cannot create", path.display())))?;
    let mut zip = zip::ZipWriter::new(file);
    let deflate =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    // The FMUs are zips already.
    let stored = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    zip.start_file(SSD_NAME, deflate).map_err(zip_err(format!("{}: zip", path.display())))?;
    zip.write_all(system.to_xml().as_bytes()).map_err(io(format!("{}: write", path.display())))?;
    for (inner, src) in resources {
        let bytes = std::fs::read(src).map_err(io(format!("{}: cannot read", src.display())))?;
        zip.start_file(inner.as_str(), stored).map_err(zip_err(format!("{}: zip", path.display())))?;
        zip.write_all(&bytes).map_err(io(format!("{}: write", path.display())))?;
    }
    zip.finish().map_err(zip_err(format!("{}: cannot finish the zip", path.display())))?;
    Ok(())
}

/// An opened package: its description and its files in memory.
pub struct Package {
    pub system: System,
    files: HashMap<String, Vec<u8>>,
}

impl Package {
    /// Read a `.ssp` zip, or a `.ssd` file whose sources are relative to its folder.
    pub fn open(path: &Path) -> Result<Package> {
        let shown = path.display().to_string();
        if path.extension().is_some_and(|e| e == "ssd") {
            let text = std::fs::read_to_string(path).map_err(io(format!("{shown}: cannot read")))?;
            let system = System::parse(&text, &shown)?;
            let dir = path.parent().unwrap_or(Path::new("."));
            let mut files = HashMap::new();
            for c in &system.components {
                if let Ok(b) = std::fs::read(dir.join(&c.source)) {
                    files.insert(c.source.clone(), b);
                }
            }
            return Ok(Package { system, files });
        }
        let f = std::fs::File::open(path).map_err(io(format!("{shown}: cannot read")))?;
        let mut zip =
            zip::ZipArchive::new(f).map_err(zip_err(format!("{shown}: not an SSP package (zip)")))?;
        let mut text = String::new();
        zip.by_name(SSD_NAME)
            .map_err(zip_err(format!("{shown}: no {SSD_NAME} at the package root")))?
            .read_to_string(&mut text)
            .map_err(io(format!("{shown}: {SSD_NAME}: cannot read")))?;
        let system = System::parse(&text, &format!("{shown}!/{SSD_NAME}"))?;
        let mut files = HashMap::new();
        for c in &system.components {
            if files.contains_key(&c.source) {
                continue;
            }
            if let Ok(mut entry) = zip.by_name(&c.source) {
                let mut b = Vec::new();
                entry.read_to_end(&mut b).map_err(io(format!("{shown}: {}: cannot read", c.source)))?;
                files.insert(c.source.clone(), b);
            }
        }
        Ok(Package { system, files })
    }

    /// The bytes of a component's FMU, or an error naming the component.
    pub fn fmu_bytes(&self, c: &Component) -> Result<&[u8], SspError> {
        self.files.get(&c.source).map(Vec::as_slice).ok_or_else(|| {
            self.system.error(
                c.line,
                c.describe(),
                format!("missing FMU: the package has no file `{}`", c.source),
            )
        })
    }
}
