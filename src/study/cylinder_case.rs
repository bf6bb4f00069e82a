//! What a cylinder comparison (`study::cylinder`) needs of a run folder: its scales, the
//! cylinder (the case's one `circle` wall), the probe of its front and rear points and the line
//! probe of its wake, from `summary.json`'s settings or, for a run that stopped early, those of
//! its `checkpoint.json`.

use crate::error::{Error, Result};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// A run folder read for the comparison.
#[derive(Debug, Clone)]
pub struct CylinderRun {
    /// The folder.
    pub dir: PathBuf,
    /// `rho U L / eta`.
    pub re: f64,
    /// Pa per unit of the run's pressure: `eta U / L`.
    pub pressure_unit: f64,
    /// m per unit length: `L`.
    pub length_unit: f64,
    /// `[loads]`' `D` and `U` (units of `L` and `U`).
    pub reference_length: f64,
    /// See `reference_length`.
    pub reference_speed: f64,
    /// The cylinder's wall name (walls.csv's `wall`).
    pub wall: String,
    /// `x` of its rear point (centre plus radius).
    pub rear_x: f64,
    centre: [f64; 2],
    radius: f64,
    probes: Vec<Value>,
    wall_loads: Option<Value>,
}

/// A probe holding the front and rear points: its name and their indices in it.
pub struct Probe {
    /// `[[probe]] name`.
    pub name: String,
    /// Index of the front point `centre - (r, 0)`.
    pub front: usize,
    /// Index of the rear point `centre + (r, 0)`.
    pub rear: usize,
}

impl CylinderRun {
    /// Reads `dir`'s `summary.json` (or `checkpoint.json`).
    pub fn read(dir: &Path) -> Result<Self> {
        let (settings, wall_loads) = match read_json(dir, "summary.json") {
            Ok(s) => (s["settings"].clone(), Some(s["wall_loads"].clone())),
            Err(_) => (read_json(dir, "checkpoint.json")?["settings"].clone(), None),
        };
        let bad = |m: String| Error::Argument {
            flag: dir.display().to_string(),
            message: m,
        };
        let number = |table: &str, key: &str| {
            settings[table][key]
                .as_f64()
                .ok_or_else(|| bad(format!("the settings have no {table}.{key}")))
        };
        let (rho, eta) = (number("physics", "rho")?, number("physics", "eta")?);
        let (l, u) = (number("physics", "length")?, number("physics", "velocity")?);
        let circles: Vec<&Value> = settings["wall"]
            .as_array()
            .map(|w| w.iter().filter(|w| w["shape"] == "circle").collect())
            .unwrap_or_default();
        let [cylinder] = circles.as_slice() else {
            let m = format!("{} circle walls: one (the cylinder) needed", circles.len());
            return Err(bad(m));
        };
        let pair = |v: &Value| Some([v[0].as_f64()?, v[1].as_f64()?]);
        let centre = pair(&cylinder["centre"]).ok_or_else(|| bad("no cylinder centre".into()))?;
        let radius = cylinder["radius"].as_f64().unwrap_or(f64::NAN);
        Ok(Self {
            dir: dir.to_path_buf(),
            re: rho * u * l / eta,
            pressure_unit: eta * u / l,
            length_unit: l,
            reference_length: number("loads", "reference_length")?,
            reference_speed: number("loads", "reference_speed")?,
            wall: cylinder["name"].as_str().unwrap_or("").to_string(),
            rear_x: centre[0] + radius,
            centre,
            radius,
            probes: settings["probe"].as_array().cloned().unwrap_or_default(),
            wall_loads,
        })
    }

    /// A failed comparison naming the run.
    pub fn invalid(&self, message: String) -> Error {
        Error::Validation {
            run: self.dir.display().to_string(),
            message,
        }
    }

    /// The cylinder's `[cD, cL]` from the steady momentum balance (summary.json).
    pub fn volume_coefficients(&self) -> Option<[f64; 2]> {
        let loads = self.wall_loads.as_ref()?.as_array()?;
        let c = loads.iter().find(|l| l["wall"] == self.wall.as_str())?;
        Some([
            c["volume_drag_coefficient"].as_f64()?,
            c["volume_lift_coefficient"].as_f64()?,
        ])
    }

    /// The probe holding the front and rear points (to 1e-6 of the radius).
    pub fn front_rear(&self) -> Result<Probe> {
        let [cx, cy] = self.centre;
        let near = |p: &Value, x: f64| {
            let d = |k: usize, c: f64| p[k].as_f64().map_or(f64::INFINITY, |v| (v - c).abs());
            d(0, x).max(d(1, cy)) <= 1e-6 * self.radius
        };
        for probe in &self.probes {
            let points = probe["points"].as_array().cloned().unwrap_or_default();
            let front = points.iter().position(|p| near(p, cx - self.radius));
            let rear = points.iter().position(|p| near(p, cx + self.radius));
            if let (Some(front), Some(rear)) = (front, rear) {
                let name = probe["name"].as_str().unwrap_or("").to_string();
                return Ok(Probe { name, front, rear });
            }
        }
        Err(self.invalid(format!(
            "no [[probe]] holds both the cylinder's front and rear points ({}, {cy}) and ({}, {cy})",
            cx - self.radius,
            cx + self.radius
        )))
    }

    /// The name of a line probe along the centre-line `y = centre` starting behind the rear.
    pub fn wake(&self) -> Result<String> {
        let cy = self.centre[1];
        let on_line = |p: &Value| {
            let y = |e: &str| p[e][1].as_f64().unwrap_or(f64::NAN);
            let x0 = p["from"][0].as_f64().unwrap_or(f64::NAN);
            (y("from") - cy).abs() <= 1e-6 * self.radius
                && (y("to") - cy).abs() <= 1e-6 * self.radius
                && x0 >= self.rear_x - 1e-6 * self.radius
        };
        self.probes
            .iter()
            .find(|p| on_line(p))
            .and_then(|p| p["name"].as_str().map(String::from))
            .ok_or_else(|| {
                self.invalid(format!(
                    "no line [[probe]] along y = {cy} from behind the rear point x = {}",
                    self.rear_x
                ))
            })
    }
}

fn read_json(dir: &Path, file: &str) -> Result<Value> {
    let path = dir.join(file);
    let bad = |message: String| Error::Argument {
        flag: path.display().to_string(),
        message,
    };
    let text = std::fs::read_to_string(&path).map_err(|e| bad(format!("cannot read: {e}")))?;
    serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))
}
