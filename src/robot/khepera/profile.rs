//! An IR profile: the parameters of the IR model ([`super::ir`]) for one
//! robot, per sensor and global, with a commented TOML file format and a
//! content hash. The built-in default holds the hand-set constants the
//! simulator has always used; `irmodel calibrate` fits one to measured sweeps.
//!
//! File format (distances from the body edge in mm, angles in degrees):
//! ```toml
//! background_mean = 3.0      # ambient reading, counts
//! background_sd = 3.0        # its standard deviation, counts
//! noise_rel = 0.05           # relative sd of the multiplicative noise
//! rays = 15                  # rays over each sensor's cone (odd), optional
//! max_range_m = 0.08         # rays are cast this far (m), optional
//! [[sensor]]                 # exactly 8, sensor 0 first
//! gain = 1.0                 # response multiplier
//! half_distance_mm = 24.0    # d½: a white wall ahead reads 500 here (gain 1)
//! decay_mm = 5.5             # λ: exponential decay length
//! cone_half_deg = 10.0       # δ½: a ray this far off the axis weighs 1/2
//! incidence_exponent = 6.0   # n of the incidence factor cos^n(φ)
//! ```

use super::{N_SENSORS, SENSOR_LAYOUT_DEG};
use crate::support::error::{Error, Result};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::Path;
use toml::Spanned;

/// The name that selects the built-in profile instead of a file.
pub const DEFAULT_NAME: &str = "default";

/// The IR model's parameters (per-sensor arrays, sensor 0 first).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IrProfile {
    /// Response multiplier of each sensor (1: a white wall at d½ reads 500).
    #[serde(default = "ones")]
    pub gain: [f64; N_SENSORS],
    /// Distance from the body edge at which each sensor reads 500 (d½), mm.
    pub half_distance_mm: [f64; N_SENSORS],
    /// Exponential decay length λ of each sensor, mm.
    pub decay_mm: [f64; N_SENSORS],
    /// Cone half-width δ½ at which the ray weight is 1/2, degrees.
    #[serde(deserialize_with = "one_or_each")]
    pub cone_half_deg: [f64; N_SENSORS],
    /// Rays over each cone (odd, so one lies on the axis).
    pub rays: usize,
    /// Exponent n of the incidence factor cos^n(φ).
    #[serde(deserialize_with = "one_or_each")]
    pub incidence_exponent: [f64; N_SENSORS],
    /// Relative standard deviation of the multiplicative noise.
    pub noise_rel: f64,
    /// Background (ambient) mean and standard deviation, counts.
    pub background_mean: f64,
    pub background_sd: f64,
    /// Rays are cast up to this distance from the sensor, m.
    pub max_range_m: f64,
    /// How well a fit determined the parameters (`irmodel calibrate`
    /// writes them); not used by the simulation and not in [`Self::hash`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub standard_errors: Option<StandardErrors>,
}

/// Standard errors of a fitted profile, from the parameter covariance at
/// the fit (see `calibration::fit`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StandardErrors {
    /// Residual standard deviation of the fit (counts), which scales them.
    pub residual_sd: f64,
    /// Of the background mean, counts.
    pub background_mean: f64,
    /// Per sensor, sensor 0 first.
    pub sensor: [SensorErrors; N_SENSORS],
}

/// Standard errors of one sensor's fitted parameters (same units as the
/// parameters).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorErrors {
    pub gain: f64,
    pub half_distance_mm: f64,
    /// Of the effective half distance d½ + λ·ln(gain), the combination of
    /// gain and d½ the readings determine.
    pub effective_half_distance_mm: f64,
    pub decay_mm: f64,
    pub cone_half_deg: f64,
    pub incidence_exponent: f64,
}

impl SensorErrors {
    /// The six values with their field names, in file order.
    pub fn fields(&self) -> [(&'static str, f64); 6] {
        [
            ("gain", self.gain),
            ("half_distance_mm", self.half_distance_mm),
            (
                "effective_half_distance_mm",
                self.effective_half_distance_mm,
            ),
            ("decay_mm", self.decay_mm),
            ("cone_half_deg", self.cone_half_deg),
            ("incidence_exponent", self.incidence_exponent),
        ]
    }
}

impl StandardErrors {
    /// Every value is finite and non-negative; the message names the field.
    fn validate(&self) -> Result<(), String> {
        let globals = [
            ("standard_errors.residual_sd", self.residual_sd),
            ("standard_errors.background_mean", self.background_mean),
        ];
        let sensors = self.sensor.iter().enumerate().flat_map(|(i, s)| {
            s.fields()
                .map(|(f, v)| (format!("standard_errors.sensor[{i}].{f}"), v))
        });
        for (name, v) in globals
            .iter()
            .map(|(n, v)| (n.to_string(), *v))
            .chain(sensors)
        {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("`{name}` must be a finite number ≥ 0, got {v}"));
            }
        }
        Ok(())
    }
}

fn ones() -> [f64; N_SENSORS] {
    [1.0; N_SENSORS]
}

/// Reads a per-sensor array, or one number for all sensors (manifests
/// written before profiles had per-sensor cones and exponents).
fn one_or_each<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<[f64; N_SENSORS], D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum OneOrEach {
        One(f64),
        Each([f64; N_SENSORS]),
    }
    Ok(match OneOrEach::deserialize(d)? {
        OneOrEach::One(v) => [v; N_SENSORS],
        OneOrEach::Each(a) => a,
    })
}

impl Default for IrProfile {
    /// Per-sensor d½ and λ are fixed "calibration" values inside the
    /// published ranges (d½ 22–27 mm, λ 3.5–7.5 mm), so the sensors differ
    /// as real ones do while every run is reproducible.
    fn default() -> Self {
        IrProfile {
            gain: ones(),
            half_distance_mm: [24.0, 25.0, 23.0, 24.5, 26.0, 22.5, 25.5, 23.5],
            decay_mm: [5.5, 6.0, 5.0, 5.8, 6.5, 4.5, 6.8, 5.2],
            cone_half_deg: [10.0; N_SENSORS],
            rays: 15,
            incidence_exponent: [6.0; N_SENSORS],
            noise_rel: 0.05,
            background_mean: 3.0,
            background_sd: 3.0,
            max_range_m: 0.08,
            standard_errors: None,
        }
    }
}

/// The five fitted parameters of one sensor, by field name, with their
/// valid range (inclusive bounds; the lower one exclusive where `open`).
pub struct SensorField {
    pub name: &'static str,
    pub min: f64,
    pub max: f64,
    pub open_min: bool,
}

/// The per-sensor fields in file order.
pub const SENSOR_FIELDS: [SensorField; 5] = [
    SensorField {
        name: "gain",
        min: 0.0,
        max: 100.0,
        open_min: true,
    },
    SensorField {
        name: "half_distance_mm",
        min: 0.0,
        max: 500.0,
        open_min: true,
    },
    SensorField {
        name: "decay_mm",
        min: 0.0,
        max: 500.0,
        open_min: true,
    },
    SensorField {
        name: "cone_half_deg",
        min: 0.0,
        max: 60.0,
        open_min: true,
    },
    SensorField {
        name: "incidence_exponent",
        min: 0.0,
        max: 100.0,
        open_min: false,
    },
];

/// Checks one value against `[min, max]` (or `(min, max]`), naming `field`.
fn check_range(field: &str, v: f64, min: f64, max: f64, open_min: bool) -> Result<(), String> {
    let low_ok = if open_min { v > min } else { v >= min };
    if v.is_finite() && low_ok && v <= max {
        return Ok(());
    }
    let lo = if open_min { "(" } else { "[" };
    Err(format!(
        "`{field}` must be a finite number in {lo}{min}, {max}], got {v}"
    ))
}

impl IrProfile {
    /// Sensor `i`'s five fitted parameters, in [`SENSOR_FIELDS`] order.
    pub fn sensor(&self, i: usize) -> [f64; 5] {
        [
            self.gain[i],
            self.half_distance_mm[i],
            self.decay_mm[i],
            self.cone_half_deg[i],
            self.incidence_exponent[i],
        ]
    }

    /// Sets sensor `i`'s five parameters, in [`SENSOR_FIELDS`] order.
    pub fn set_sensor(&mut self, i: usize, v: [f64; 5]) {
        self.gain[i] = v[0];
        self.half_distance_mm[i] = v[1];
        self.decay_mm[i] = v[2];
        self.cone_half_deg[i] = v[3];
        self.incidence_exponent[i] = v[4];
    }

    /// The global fields and their valid ranges: (name, value, min, max, open_min).
    fn globals(&self) -> [(&'static str, f64, f64, f64, bool); 5] {
        [
            ("background_mean", self.background_mean, 0.0, 1023.0, false),
            ("background_sd", self.background_sd, 0.0, 1023.0, false),
            ("noise_rel", self.noise_rel, 0.0, 1.0, false),
            ("rays", self.rays as f64, 1.0, 255.0, false),
            ("max_range_m", self.max_range_m, 0.0, 1.0, true),
        ]
    }

    /// Checks every field: finite and in range; `rays` odd. The message
    /// names the field, e.g. `sensor[3].decay_mm`.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v, min, max, open) in self.globals() {
            check_range(name, v, min, max, open)?;
        }
        if self.rays.is_multiple_of(2) {
            return Err(format!(
                "`rays` must be odd (one ray on the axis), got {}",
                self.rays
            ));
        }
        for i in 0..N_SENSORS {
            for (f, v) in SENSOR_FIELDS.iter().zip(self.sensor(i)) {
                check_range(
                    &format!("sensor[{i}].{}", f.name),
                    v,
                    f.min,
                    f.max,
                    f.open_min,
                )?;
            }
        }
        match &self.standard_errors {
            Some(se) => se.validate(),
            None => Ok(()),
        }
    }

    /// SHA-256 of the canonical serialisation (compact JSON of the values in
    /// field order, standard errors left out): the same numbers give the same
    /// hash, whatever the file's comments or layout.
    pub fn hash(&self) -> String {
        let values = IrProfile {
            standard_errors: None,
            ..self.clone()
        };
        let json = serde_json::to_string(&values).expect("a profile always encodes");
        crate::support::io::sha256_hex(json.as_bytes())
    }

    /// The built-in profile (`default`) or a profile file.
    pub fn load(name_or_path: &str) -> Result<IrProfile> {
        if name_or_path == DEFAULT_NAME {
            return Ok(IrProfile::default());
        }
        let path = Path::new(name_or_path);
        IrProfile::from_toml(path, &crate::support::io::read_string(path)?)
    }

    /// Parses and validates a profile TOML; errors name the file, the line and the field.
    pub fn from_toml(path: &Path, text: &str) -> Result<IrProfile> {
        let file: ProfileFile = crate::support::io::parse_toml(path, text)?;
        let bad = |span: std::ops::Range<usize>, msg: String| {
            let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
            Error::format(path, format!("line {line}: {msg}"))
        };
        if file.sensor.len() != N_SENSORS {
            return Err(Error::format(
                path,
                format!(
                    "expected {N_SENSORS} [[sensor]] tables (sensor 0 first), got {}",
                    file.sensor.len()
                ),
            ));
        }
        let d = IrProfile::default();
        let mut p = IrProfile {
            rays: file.rays.as_ref().map(|r| *r.get_ref()).unwrap_or(d.rays),
            max_range_m: file
                .max_range_m
                .as_ref()
                .map(|m| *m.get_ref())
                .unwrap_or(d.max_range_m),
            background_mean: *file.background_mean.get_ref(),
            background_sd: *file.background_sd.get_ref(),
            noise_rel: *file.noise_rel.get_ref(),
            ..d
        };
        let spans = [
            Some(file.background_mean.span()),
            Some(file.background_sd.span()),
            Some(file.noise_rel.span()),
            file.rays.as_ref().map(|r| r.span()),
            file.max_range_m.as_ref().map(|m| m.span()),
        ];
        for ((name, v, min, max, open), span) in p.globals().into_iter().zip(spans) {
            if let Some(span) = span {
                check_range(name, v, min, max, open).map_err(|m| bad(span, m))?;
            }
        }
        if let Some(r) = file.rays.as_ref().filter(|r| r.get_ref().is_multiple_of(2)) {
            return Err(bad(
                r.span(),
                format!(
                    "`rays` must be odd (one ray on the axis), got {}",
                    r.get_ref()
                ),
            ));
        }
        for (i, s) in file.sensor.iter().enumerate() {
            let fields = [
                &s.gain,
                &s.half_distance_mm,
                &s.decay_mm,
                &s.cone_half_deg,
                &s.incidence_exponent,
            ];
            for (f, v) in SENSOR_FIELDS.iter().zip(fields) {
                check_range(
                    &format!("sensor[{i}].{}", f.name),
                    *v.get_ref(),
                    f.min,
                    f.max,
                    f.open_min,
                )
                .map_err(|m| bad(v.span(), m))?;
            }
            p.set_sensor(i, fields.map(|v| *v.get_ref()));
        }
        if let Some(se) = &file.standard_errors {
            let sensor: [SensorErrors; N_SENSORS] =
                se.get_ref().sensor.clone().try_into().map_err(|v: Vec<_>| {
                    bad(
                        se.span(),
                        format!(
                            "expected {N_SENSORS} [[standard_errors.sensor]] tables (sensor 0 first), got {}",
                            v.len()
                        ),
                    )
                })?;
            let errors = StandardErrors {
                residual_sd: se.get_ref().residual_sd,
                background_mean: se.get_ref().background_mean,
                sensor,
            };
            errors.validate().map_err(|m| bad(se.span(), m))?;
            p.standard_errors = Some(errors);
        }
        p.validate().map_err(|m| Error::format(path, m))?; // checked above; kept in step
        Ok(p)
    }

    /// The profile as commented TOML: `header` (each line becomes a `# `
    /// comment) and then every field with what it means.
    pub fn to_toml(&self, header: &str) -> String {
        let mut out = String::new();
        for line in header.lines() {
            out.push_str(&format!("# {line}\n").replace("# \n", "#\n"));
        }
        if !header.is_empty() {
            out.push_str("#\n");
        }
        out.push_str(&format!(
            "# IR profile for irmodel's Khepera I infrared model (sha256 of the values: {}).\n\
             # One ray off a sensor's axis by δ, hitting a surface at distance d (from the\n\
             # body edge, mm) with incidence φ and reflectance ρ, returns\n\
             #   gain · w(δ) · ρ · cos^n(φ) · 500 · exp(−(d − d½) / λ),  w(δ) = exp(−ln2 · (δ/δ½)^4);\n\
             # the fan is normalised so a white wall straight ahead at d½ reads 500 · gain;\n\
             # then reading = mean · (1 + noise_rel · N(0,1)) + N(background_mean, background_sd²),\n\
             # rounded and clamped to 0–1023.\n\n",
            self.hash()
        ));
        out.push_str(&format!("# Ambient reading with nothing in range: mean and sd, counts.\nbackground_mean = {:?}\nbackground_sd = {:?}\n", self.background_mean, self.background_sd));
        out.push_str(&format!(
            "# Relative sd of the multiplicative reading noise.\nnoise_rel = {:?}\n",
            self.noise_rel
        ));
        out.push_str(&format!("# Rays cast over each sensor's cone (odd), and how far (m).\nrays = {}\nmax_range_m = {:?}\n", self.rays, self.max_range_m));
        for (i, (dir, rim)) in SENSOR_LAYOUT_DEG.iter().enumerate() {
            out.push_str(&format!(
                "\n# Sensor {i}: looks at {dir}°, sits at {rim}° on the rim (CCW from the heading).\n[[sensor]]\n"
            ));
            let notes = [
                "response multiplier",
                "d½: distance where a white wall ahead reads 500 (at gain 1), mm",
                "λ: exponential decay length, mm",
                "δ½: a ray this far off the axis weighs 1/2, degrees",
                "n: incidence fall-off cos^n(φ)",
            ];
            for ((f, v), note) in SENSOR_FIELDS.iter().zip(self.sensor(i)).zip(notes) {
                out.push_str(&format!("{} = {v:?}  # {note}\n", f.name));
            }
        }
        if let Some(se) = &self.standard_errors {
            out.push_str(&format!(
                "\n# Standard errors of the fit (same units as the parameters), from the\n\
                 # parameter covariance at the fit scaled by the residual sd; they\n\
                 # do not change the simulation. Gain and d½ are not separately\n\
                 # identifiable: the readings fix d½ + λ·ln(gain) (effective_half_distance_mm).\n\
                 [standard_errors]\nresidual_sd = {:?}  # counts\nbackground_mean = {:?}  # counts\n",
                se.residual_sd, se.background_mean
            ));
            for (i, s) in se.sensor.iter().enumerate() {
                out.push_str(&format!("\n# Sensor {i}.\n[[standard_errors.sensor]]\n"));
                for (f, v) in s.fields() {
                    out.push_str(&format!("{f} = {v:?}\n"));
                }
            }
        }
        out
    }
}

/// The TOML file as written; spans let errors name the line.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileFile {
    background_mean: Spanned<f64>,
    background_sd: Spanned<f64>,
    noise_rel: Spanned<f64>,
    rays: Option<Spanned<usize>>,
    max_range_m: Option<Spanned<f64>>,
    sensor: Vec<SensorFile>,
    standard_errors: Option<Spanned<StandardErrorsFile>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StandardErrorsFile {
    residual_sd: f64,
    background_mean: f64,
    sensor: Vec<SensorErrors>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorFile {
    gain: Spanned<f64>,
    half_distance_mm: Spanned<f64>,
    decay_mm: Spanned<f64>,
    cone_half_deg: Spanned<f64>,
    incidence_exponent: Spanned<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<IrProfile> {
        IrProfile::from_toml(Path::new("p.toml"), text)
    }

    #[test]
    fn default_round_trips_through_toml() {
        let d = IrProfile::default();
        let text = d.to_toml("made by a test\n\nsecond paragraph");
        assert!(text.starts_with("# made by a test\n#\n# second paragraph\n"));
        let back = parse(&text).unwrap();
        assert_eq!(back, d);
        assert_eq!(back.hash(), d.hash());
        let mut other = d.clone();
        other.decay_mm[3] += 1e-9;
        assert_ne!(other.hash(), d.hash());
        assert!(d.validate().is_ok());
    }

    #[test]
    fn standard_errors_round_trip_and_stay_out_of_the_hash() {
        let e = SensorErrors {
            gain: 0.4,
            half_distance_mm: 2.5,
            effective_half_distance_mm: 0.02,
            decay_mm: 0.01,
            cone_half_deg: 0.03,
            incidence_exponent: 0.02,
        };
        let p = IrProfile {
            standard_errors: Some(StandardErrors {
                residual_sd: 4.5,
                background_mean: 0.03,
                sensor: [e; N_SENSORS],
            }),
            ..IrProfile::default()
        };
        let text = p.to_toml("");
        assert_eq!(parse(&text).unwrap(), p);
        assert_eq!(p.hash(), IrProfile::default().hash());
        let bad = text.replacen("decay_mm = 0.01", "decay_mm = -0.01", 1);
        let msg = parse(&bad).unwrap_err().to_string();
        assert!(
            msg.contains("standard_errors.sensor[0].decay_mm") && msg.contains("line"),
            "{msg}"
        );
        let short = text.replacen("[[standard_errors.sensor]]", "", 1);
        assert!(parse(&short).is_err());
    }

    #[test]
    fn legacy_json_with_scalar_cone_loads() {
        let legacy = r#"{"half_distance_mm":[24.0,25.0,23.0,24.5,26.0,22.5,25.5,23.5],
            "decay_mm":[5.5,6.0,5.0,5.8,6.5,4.5,6.8,5.2],"cone_half_deg":10.0,"rays":15,
            "incidence_exponent":6.0,"noise_rel":0.05,"background_mean":3.0,
            "background_sd":3.0,"max_range_m":0.08}"#;
        let p: IrProfile = serde_json::from_str(legacy).unwrap();
        assert_eq!(p, IrProfile::default());
    }

    #[test]
    fn bad_fields_name_line_and_field() {
        let good = IrProfile::default().to_toml("");
        // The 4th sensor's decay length made negative.
        let mut n = 0;
        let bad: String = good
            .lines()
            .map(|l| {
                if l.starts_with("decay_mm") {
                    n += 1;
                    if n == 4 {
                        return "decay_mm = -1.0".to_string();
                    }
                }
                l.to_string()
            })
            .collect::<Vec<_>>()
            .join("\n");
        let e = parse(&bad).unwrap_err().to_string();
        let want_line = bad.lines().position(|l| l == "decay_mm = -1.0").unwrap() + 1;
        assert!(
            e.contains("sensor[3].decay_mm") && e.contains(&format!("line {want_line}")),
            "{e}"
        );
        assert!(e.starts_with("p.toml"), "{e}");

        let e = parse(&good.replace("noise_rel = 0.05", "noise_rel = nan"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("noise_rel"), "{e}");
        let e = parse(&good.replace("rays = 15", "rays = 14"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("rays") && e.contains("odd"), "{e}");
        let e = parse(&good.replace("noise_rel = 0.05", "noise_rel = 0.05\nnoise = 1.0"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("noise") && e.contains("line"), "{e}");
        let e = parse(&good.replacen("[[sensor]]", "", 1))
            .unwrap_err()
            .to_string();
        assert!(e.contains("8 [[sensor]]") || e.contains("line"), "{e}");
        let e = parse(&good.replace("cone_half_deg = 10.0", "cone_half_deg = 0.0"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("sensor[0].cone_half_deg"), "{e}");
    }
}
