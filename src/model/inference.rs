//! A trained inverse sensor model, loaded from its folder: the local map of
//! one IR reading in one batched forward pass (the mapping loop's per
//! iteration call, paper Sec. 4).

use super::local::{features, LocalMapSpec, N_INPUTS};
use super::network::{inference_device, predict_rows, InverseSensorNet, N_HIDDEN};
use super::{ModelMetadata, METADATA_FILE, METADATA_VERSION};
use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::io;
use crate::khepera::{IrReading, IR_MAX, N_SENSORS};
use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::Bytes;
use burn::tensor::Device;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

/// A loaded model: network, local-map spec and metadata.
#[derive(Debug)]
pub struct InverseSensorModel {
    net: InverseSensorNet,
    device: Device,
    metadata: ModelMetadata,
    model_hash: String,
}

impl InverseSensorModel {
    /// Loads `dir/metadata.json` and the model file it names. Every failure
    /// (missing file, bad JSON, a feature layout this build does not
    /// compute, a model file that is corrupted, truncated or from another
    /// model) is a one-line error naming the file.
    pub fn load(dir: &Path) -> Result<Self> {
        if !dir.is_dir() {
            return Err(Error::invalid(format!(
                "{}: no such model folder (train one with `irmodel train --out {}`)",
                dir.display(),
                dir.display()
            )));
        }
        let meta_path = dir.join(METADATA_FILE);
        let metadata: ModelMetadata = io::read_json(&meta_path)?;
        io::check_version(&meta_path, metadata.format_version, METADATA_VERSION)?;
        metadata
            .layout
            .check()
            .map_err(|m| Error::format(&meta_path, m))?;
        if metadata.layout.spec() != metadata.training.spec {
            return Err(Error::format(
                &meta_path,
                "`layout` and `spec` give different local maps (R or cell size)",
            ));
        }
        let name = &metadata.model_file;
        if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
            return Err(Error::format(
                &meta_path,
                format!("model_file `{name}` must be a file name inside the model folder"),
            ));
        }
        let model_path = dir.join(name);
        let bytes = io::read_bytes(&model_path)?;
        let model_hash = io::sha256_hex(&bytes);
        if model_hash != metadata.model_sha256 {
            return Err(Error::format(
                &model_path,
                format!("SHA-256 {model_hash} does not match metadata.json: the file is corrupted or belongs to another model"),
            ));
        }
        if metadata.layout_sha256 != super::layout_sha256(&model_hash, &metadata.layout) {
            return Err(Error::format(
                &meta_path,
                "`layout_sha256` does not match the layout and the weights: the layout (R, cell size or inputs) was changed after training",
            ));
        }
        let device = inference_device();
        let net = decode_net(&model_path, bytes, &device)?;
        let shapes = net.weight_shapes();
        if shapes != [[N_INPUTS, N_HIDDEN], [N_HIDDEN, 1]] {
            return Err(Error::format(
                &model_path,
                format!("weight shapes {shapes:?}, expected a 12-10-1 network [[12, 10], [10, 1]]"),
            ));
        }
        Ok(InverseSensorModel {
            net,
            device,
            metadata,
            model_hash,
        })
    }

    /// Wraps a freshly trained network (no folder needed).
    pub fn from_trained(net: InverseSensorNet, metadata: ModelMetadata) -> Self {
        let device = inference_device();
        InverseSensorModel {
            net: net.to_device(&device),
            device,
            model_hash: metadata.model_sha256.clone(),
            metadata,
        }
    }

    /// P(occupied) of each cell (robot frame, metres) for reading `ir`, in
    /// one batched forward pass.
    pub fn predict(&self, ir: &IrReading, cells: &[Vec2]) -> Vec<f64> {
        let spec = self.spec();
        let mut rows = Vec::with_capacity(cells.len() * N_INPUTS);
        for c in cells {
            rows.extend_from_slice(&features(ir, *c, &spec));
        }
        predict_rows(&self.net, rows, &self.device)
            .into_iter()
            .map(f64::from)
            .collect()
    }

    /// The local map's cells and their P(occupied) for reading `ir`.
    pub fn local_map(&self, ir: &IrReading) -> (Vec<Vec2>, Vec<f64>) {
        let cells = self.spec().cells();
        let p = self.predict(ir, &cells);
        (cells, p)
    }

    /// The local map (R, cell size) the model was trained for.
    pub fn spec(&self) -> LocalMapSpec {
        self.metadata.layout.spec()
    }

    pub fn metadata(&self) -> &ModelMetadata {
        &self.metadata
    }

    /// SHA-256 of the model file.
    pub fn model_hash(&self) -> &str {
        &self.model_hash
    }

    pub fn network(&self) -> &InverseSensorNet {
        &self.net
    }
}

/// Local maps as CSV `reading,x,y,p`: readings numbered from 1 in input
/// order, cell centres `cells` (robot frame, metres, x forward, y left) and
/// each reading's P(occupied) in `maps`.
pub fn local_maps_csv(cells: &[Vec2], maps: &[Vec<f64>]) -> String {
    let mut out = String::from("reading,x,y,p\n");
    for (k, p) in maps.iter().enumerate() {
        for (c, v) in cells.iter().zip(p) {
            out.push_str(&format!("{},{:.4},{:.4},{v:.5}\n", k + 1, c.x, c.y));
        }
    }
    out
}

/// Decodes a burnpack file's `bytes` into the network, refusing anything
/// but exactly the bytes burn writes for it (trailing data included).
fn decode_net(path: &Path, bytes: Vec<u8>, device: &Device) -> Result<InverseSensorNet> {
    let len = bytes.len();
    let bad = |e: String| Error::format(path, format!("not a valid burn model file: {e}"));
    // burn returns errors for malformed files; the guard keeps any panic
    // on unforeseen input from escaping as a crash.
    let loaded = catch_unwind(AssertUnwindSafe(|| {
        let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes))?;
        let net = InverseSensorNet::blank(device).try_load_record(record)?;
        let again = net.clone().into_record().into_bytes()?.len();
        Ok::<_, burn::store::RecordError>((net, again))
    }));
    match loaded {
        Ok(Ok((net, again))) if again == len => Ok(net),
        Ok(Ok((_, again))) => Err(bad(format!(
            "{len} bytes, but the network it holds takes {again} (trailing or missing data)"
        ))),
        Ok(Err(e)) => Err(bad(e.to_string())),
        Err(_) => Err(bad("the loader failed".into())),
    }
}

/// Parses one reading: 8 integers 0..=1023 separated by commas and/or spaces.
pub fn parse_reading(s: &str) -> std::result::Result<IrReading, String> {
    let parts: Vec<&str> = s
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|p| !p.is_empty())
        .collect();
    if parts.len() != N_SENSORS {
        return Err(format!(
            "expected {N_SENSORS} readings R0..R7, got {} in `{}`",
            parts.len(),
            s.trim()
        ));
    }
    let mut ir = [0u16; N_SENSORS];
    for (i, (v, p)) in ir.iter_mut().zip(&parts).enumerate() {
        *v = p
            .parse::<u16>()
            .ok()
            .filter(|v| *v <= IR_MAX)
            .ok_or_else(|| format!("R{i} = `{p}` is not an integer in 0..={IR_MAX}"))?;
    }
    Ok(ir)
}

/// Reads a file of readings, one per line (blank lines and `#` comments
/// skipped; a first line with letters is taken as a header).
pub fn read_readings(path: &Path) -> Result<Vec<IrReading>> {
    let text = io::read_string(path)?;
    let mut out = Vec::new();
    let mut seen_content = false;
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let first = !seen_content;
        seen_content = true;
        match parse_reading(line) {
            Ok(r) => out.push(r),
            Err(_) if first && line.chars().any(|c| c.is_ascii_alphabetic()) => {}
            Err(m) => return Err(Error::format(path, format!("line {}: {m}", i + 1))),
        }
    }
    if out.is_empty() {
        return Err(Error::format(
            path,
            "no readings (expected lines of 8 integers 0..=1023)",
        ));
    }
    Ok(out)
}
