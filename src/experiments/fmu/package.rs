//! The FMU file: `modelDescription.xml`, `binaries/linux64/boomlab.so` (the FMU's library,
//! built from `fmu/` by cargo) and `resources/` (the scene as written, its URDF and
//! `fmu.json`: the GUID, the files' names and the overrides the FMU was exported with), so that
//! the FMU needs nothing outside it. The same scene and overrides give the same file, byte for
//! byte.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::description::{model_description, MODEL_IDENTIFIER};
use super::interface::Interface;
use crate::error::{Error, Result};
use crate::scene::{self, SceneSource};
use crate::sim::Sim;

/// `resources/fmu.json`: what the FMU's library needs to rebuild the exported simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The description's GUID.
    pub guid: String,
    /// The scene file, in `resources/`.
    pub scene: String,
    /// The machine's URDF, in `resources/`.
    pub urdf: String,
    /// The overrides of the export (`--set`), the machine's path last.
    pub sets: Vec<String>,
    /// The boomlab version that exported it.
    pub boomlab: String,
}

impl Manifest {
    /// Reads `resources/fmu.json`.
    pub fn read(resources: &Path) -> std::result::Result<Manifest, String> {
        let p = resources.join("fmu.json");
        let text = std::fs::read_to_string(&p)
            .map_err(|e| format!("{}: cannot read: {e}", p.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
    }

    /// The duration (s) of the resources' scene with the export's overrides, then `sets`.
    pub fn duration(&self, resources: &Path, sets: &[String]) -> std::result::Result<f64, String> {
        let source = resource_scene(resources, &self.scene)?;
        let all: Vec<String> = self.sets.iter().chain(sets).cloned().collect();
        Ok(load(&source, &all)?.0.duration_s)
    }

    /// The simulation of the resources' scene with the export's overrides, then `sets`, and
    /// `seed` if given; and its variables.
    pub fn build(
        &self,
        resources: &Path,
        sets: &[String],
        seed: Option<u64>,
    ) -> std::result::Result<(Sim, Interface), String> {
        let source = resource_scene(resources, &self.scene)?;
        let all: Vec<String> = self.sets.iter().chain(sets).cloned().collect();
        let (scene, model) = load(&source, &all)?;
        let scene = match seed {
            Some(s) => scene
                .patched(&model, |sc| sc.seed = s)
                .map_err(|e| e.to_string())?,
            None => scene,
        };
        let sim = Sim::new(&scene, model.clone()).map_err(|e| e.to_string())?;
        let urdf = std::fs::read_to_string(resources.join(&self.urdf)).ok();
        let iface = Interface::of(&sim, &scene, &model, urdf.as_deref());
        Ok((sim, iface))
    }
}

/// The scene the resources hold, with the FMU's own overrides.
fn resource_scene(resources: &Path, file: &str) -> Result<SceneSource, String> {
    let p = resources.join(file);
    SceneSource::from_file(&p).map_err(|e| e.to_string())
}

/// Loads the scene of the resources with `sets` (after the FMU's own) for [`Manifest::build`].
fn load(
    source: &SceneSource,
    sets: &[String],
) -> Result<(crate::scene::Scene, crate::model::MachineModel), String> {
    scene::load(source, sets).map_err(|e| e.to_string())
}

/// What an export wrote.
#[derive(Clone, Debug)]
pub struct Exported {
    /// The FMU file.
    pub path: PathBuf,
    /// Its GUID.
    pub guid: String,
    /// The outputs, inputs and parameters it has.
    pub counts: (usize, usize, usize),
}

/// A TOML string value.
fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// Writes the FMU of `source` with `sets` to `out`, its library copied from `library`.
pub fn export(
    source: &SceneSource,
    sets: &[String],
    library: &Path,
    out: &Path,
) -> Result<Exported> {
    let (scene, _) = crate::scene::load(source, sets)?;
    if scene.seed > i32::MAX as u64 {
        return Err(Error::Flag {
            flag: "--set seed".into(),
            msg: format!(
                "the FMU's seed is an fmi2Integer (32 bits): {} is above 2147483647; export with --set seed=N for a smaller N",
                scene.seed
            ),
        });
    }
    let machine = if scene.machine.is_absolute() {
        scene.machine.clone()
    } else {
        source.dir.join(&scene.machine)
    };
    let urdf_text = crate::model::urdf::text_or_builtin(&machine).ok_or_else(|| Error::Data {
        what: machine.display().to_string(),
        msg: "cannot read the scene's URDF".into(),
    })?;
    let urdf_name = machine
        .file_name()
        .map_or("machine.urdf".into(), |n| n.to_string_lossy().into_owned());
    let mut manifest = Manifest {
        guid: String::new(),
        scene: "scene.toml".into(),
        urdf: urdf_name.clone(),
        sets: sets
            .iter()
            .cloned()
            .chain([format!("machine={}", toml_string(&urdf_name))])
            .collect(),
        boomlab: env!("CARGO_PKG_VERSION").into(),
    };
    let library_bytes = std::fs::read(library).map_err(|e| Error::io(library, e))?;
    // The interface as the library will build it: from the resources, unpacked in a folder
    // of their own.
    let staging = std::env::temp_dir().join(format!(
        "boomlab-fmu-{}-{}",
        std::process::id(),
        out.file_name()
            .map_or("fmu".into(), |n| n.to_string_lossy().into_owned())
    ));
    std::fs::create_dir_all(&staging).map_err(|e| Error::io(&staging, e))?;
    let stage = |name: &str, bytes: &[u8]| -> Result<()> {
        let p = staging.join(name);
        std::fs::write(&p, bytes).map_err(|e| Error::io(&p, e))
    };
    stage(&manifest.scene, source.text.as_bytes())?;
    stage(&urdf_name, urdf_text.as_bytes())?;
    let built = manifest.build(&staging, &[], None);
    let _ = std::fs::remove_dir_all(&staging);
    let (_, iface) = built.map_err(|m| Error::Data {
        what: source.path.display().to_string(),
        msg: format!("the scene as the FMU holds it: {m}"),
    })?;
    let (xml, guid) = model_description(
        &iface,
        &scene.name,
        &format!(
            "boomlab's simulated {} (scene {}): hydraulics, MEMS sensors and encoders, stepped at {} Hz",
            scene.name,
            source.path.display(),
            scene.rates.control_hz
        ),
    );
    manifest.guid = guid.clone();
    let manifest_json = serde_json::to_string_pretty(&manifest).expect("json");
    let files: Vec<(String, &[u8])> = vec![
        ("modelDescription.xml".into(), xml.as_bytes()),
        (
            format!("binaries/linux64/{MODEL_IDENTIFIER}.so"),
            &library_bytes,
        ),
        (
            format!("resources/{}", manifest.scene),
            source.text.as_bytes(),
        ),
        (format!("resources/{urdf_name}"), urdf_text.as_bytes()),
        ("resources/fmu.json".into(), manifest_json.as_bytes()),
    ];
    write_zip(out, &files)?;
    let params = iface.vars.len() - iface.n_outputs - iface.n_inputs;
    Ok(Exported {
        path: out.to_path_buf(),
        guid,
        counts: (iface.n_outputs, iface.n_inputs, params),
    })
}

/// A zip of `files`, deflated, every entry dated 1980-01-01 so that the same files give the
/// same bytes.
fn write_zip(out: &Path, files: &[(String, &[u8])]) -> Result<()> {
    if let Some(d) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
    }
    let f = std::fs::File::create(out).map_err(|e| Error::io(out, e))?;
    let mut z = zip::ZipWriter::new(f);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let zerr = |e: zip::result::ZipError| Error::Data {
        what: out.display().to_string(),
        msg: e.to_string(),
    };
    for (name, bytes) in files {
        z.start_file(name.as_str(), opts).map_err(zerr)?;
        z.write_all(bytes).map_err(|e| Error::io(out, e))?;
    }
    z.finish().map_err(zerr)?;
    Ok(())
}
