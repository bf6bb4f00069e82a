//! `isph validate-cylinder` on run folders built from known signals: the quantities it reads
//! from them are the exact ones of those signals (to the sampling's error, bounded below), and
//! a record too short to hold two periods is a failed comparison (exit 1).

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A run folder of a DFG-like case at `u` (m/s), with `summary.json`'s settings and wall loads
/// (volume `[cD, cL]`, `null` where absent), `walls.csv` of `(t, cD, cL)` (and the momentum
/// balance's `[cD, cL]` at `t` where `balance` is given, empty fields otherwise), the
/// front/rear probe's `p_front - p_rear` and the wake probe's `u(x)` at the last frame.
struct Folder {
    u: f64,
    volume: Option<[f64; 2]>,
    loads: Vec<[f64; 3]>,
    balance: Option<fn(f64) -> [f64; 2]>,
    dp: Box<dyn Fn(f64) -> f64>,
    wake_u: fn(f64) -> f64,
}

impl Folder {
    fn write(&self, name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("isph-cyl-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let [cd, cl] = self
            .volume
            .map_or(["null".to_string(), "null".to_string()], |v| {
                v.map(|c| c.to_string())
            });
        let summary = format!(
            r#"{{"settings": {{"physics": {{"rho": 1.0, "eta": 1e-3, "length": 0.1, "velocity": {}}},
            "loads": {{"reference_length": 1.0, "reference_speed": 1.0}},
            "wall": [{{"name": "top", "shape": "segment"}},
                     {{"name": "cyl", "shape": "circle", "centre": [2.0, 2.0], "radius": 0.5}}],
            "probe": [{{"name": "wake", "from": [2.5, 2.0], "to": [4.0, 2.0], "count": 151}},
                      {{"name": "fr", "points": [[1.5, 2.0], [2.5, 2.0]]}}]}},
            "wall_loads": [{{"wall": "cyl", "volume_drag_coefficient": {},
                             "volume_lift_coefficient": {}}}]}}"#,
            self.u, cd, cl
        );
        std::fs::write(dir.join("summary.json"), summary).unwrap();
        let head = "step,t,wall,force_x,force_y,pressure_force_x,pressure_force_y,\
                    viscous_force_x,viscous_force_y,torque,drag_coefficient,lift_coefficient,\
                    volume_force_x,volume_force_y,volume_torque,volume_drag_coefficient,\
                    volume_lift_coefficient\n";
        let mut walls = head.to_string();
        let mut fr = "step,t,point,x,y,u,v,p\n".to_string();
        for (s, [t, cd, cl]) in self.loads.iter().enumerate() {
            walls.push_str(&format!("{s},{t},\"top\",0,0,0,0,0,0,0,9,9,0,0,0,9,9\n"));
            let [vd, vl] = self.balance.map_or([String::new(), String::new()], |b| {
                b(*t).map(|c| c.to_string())
            });
            walls.push_str(&format!(
                "{s},{t},\"cyl\",0,0,0,0,0,0,0,{cd},{cl},0,0,0,{vd},{vl}\n"
            ));
            fr.push_str(&format!("{s},{t},0,1.5,2,0,0,{}\n", (self.dp)(*t)));
            fr.push_str(&format!("{s},{t},1,2.5,2,0,0,0\n"));
        }
        std::fs::write(dir.join("walls.csv"), walls).unwrap();
        std::fs::write(dir.join("probe_fr.csv"), fr).unwrap();
        let mut wake = "step,t,point,x,y,u,v,p\n".to_string();
        for k in 0..151 {
            let x = 2.5 + 0.01 * k as f64;
            wake.push_str(&format!("0,0,{k},{x},2,{},0,0\n", (self.wake_u)(x)));
        }
        std::fs::write(dir.join("probe_wake.csv"), wake).unwrap();
        dir
    }
}

fn validate(dir: &Path) -> Output {
    let out = dir.join("plots");
    Command::new(env!("CARGO_BIN_EXE_isph"))
        .args(["validate-cylinder", &dir.display().to_string()])
        .args(["--out", &out.display().to_string()])
        .output()
        .expect("binary runs")
}

/// The run's value of `quantity` in the table printed for one run.
fn value(out: &Output, quantity: &str) -> f64 {
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.split(" | ").nth(2) == Some(quantity))
        .unwrap_or_else(|| panic!("no {quantity} in\n{text}"));
    line.split(" | ").nth(5).unwrap().parse().unwrap()
}

/// 2D-2 from a lift `sin(2 pi f t)` with `f = 0.3` (St = 0.3 with D = U = 1), a drag
/// `3.23 + 0.005 cos(4 pi f t)` and `p_front - p_rear = 248 + 5 sin(2 pi f t)` (units of
/// `eta U / L = 1e-2` Pa: 2.43 Pa half a period after a lift maximum), 50 samples a time
/// unit over 20 periods. The parabola through the samples gives a period to O(h^3) and a peak
/// to O(h^4) (h = 0.02, 2 pi f h = 0.038: below 1e-5 relative), dp linear in time to
/// O(h^2) (5 (2 pi f h)^2 / 8 = 9e-4 units: 1e-5 Pa). The momentum balance's coefficients,
/// `3.2 + 0.01 cos(4 pi f t)` and `0.99 sin(2 pi f t)`, give their own maxima.
#[test]
fn the_periodic_quantities_are_those_of_the_signals() {
    let f = 0.3;
    let w = 2.0 * PI * f;
    let loads: Vec<[f64; 3]> = (0..=3333)
        .map(|k| {
            let t = 0.02 * k as f64;
            [t, 3.23 + 0.005 * (2.0 * w * t).cos(), (w * t).sin()]
        })
        .collect();
    let folder = Folder {
        u: 1.0,
        volume: None,
        loads,
        balance: Some(|t| {
            let w = 2.0 * PI * 0.3;
            [3.2 + 0.01 * (2.0 * w * t).cos(), 0.99 * (w * t).sin()]
        }),
        dp: Box::new(move |t| 248.0 + 5.0 * (w * t).sin()),
        wake_u: |x| x - 3.0,
    };
    let out = validate(&folder.write("periodic"));
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    for (quantity, exact, tolerance) in [
        ("St (wall-stress lift)", 0.3, 1e-5),
        ("cL_max (wall stress)", 1.0, 1e-5),
        ("cD_max (wall stress)", 3.235, 1e-5),
        ("cL_max (momentum balance)", 0.99, 1e-5),
        ("cD_max (momentum balance)", 3.21, 1e-5),
        ("dp (Pa)", 2.43, 2e-5),
    ] {
        let v = value(&out, quantity);
        assert!(
            (v - exact).abs() <= tolerance,
            "{quantity} = {v}, exact {exact}"
        );
    }
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("| dp (Pa) | 2.46 | 2.5 | 2.43000 | -1.22%")
    );
}

/// 2D-1 from a final state: the volume coefficients of summary.json, `u = x - 3.35` along the
/// wake (La = 0.85 D = 0.085 m: linear, exact) and `p_front - p_rear = 58.7` units of
/// `eta U / L = 2e-3` Pa (0.1174 Pa).
#[test]
fn the_steady_quantities_are_those_of_the_final_state() {
    let folder = Folder {
        u: 0.2,
        volume: Some([5.58, 0.0107]),
        loads: vec![[0.0, 0.0, 0.0], [30.0, 5.3, 0.0104]],
        balance: None,
        dp: Box::new(|_| 58.7),
        wake_u: |x| x - 3.35,
    };
    let out = validate(&folder.write("steady"));
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    for (quantity, exact) in [
        ("cD (momentum balance)", 5.58),
        ("cL (momentum balance)", 0.0107),
        ("cD (wall stress)", 5.3),
        ("La (m)", 0.085),
        ("dp (Pa)", 0.1174),
    ] {
        let v = value(&out, quantity);
        assert!((v - exact).abs() <= 1e-9, "{quantity} = {v}, exact {exact}");
    }
    assert!(dir_has_plots(
        &std::env::temp_dir().join(format!("isph-cyl-{}-steady/plots", std::process::id()))
    ));
}

fn dir_has_plots(dir: &std::path::Path) -> bool {
    ["cylinder_drag.png", "cylinder_lift.png"]
        .iter()
        .all(|f| dir.join(f).is_file())
}

/// A lift record of one period has fewer than three maxima: exit 1, saying so.
#[test]
fn a_record_shorter_than_two_periods_fails() {
    let loads: Vec<[f64; 3]> = (0..=200)
        .map(|k| {
            let t = 0.02 * k as f64;
            [t, 3.2, (2.0 * PI * 0.3 * t).sin()]
        })
        .collect();
    let folder = Folder {
        u: 1.0,
        volume: None,
        loads,
        balance: None,
        dp: Box::new(|_| 0.0),
        wake_u: |x| x - 3.0,
    };
    let out = validate(&folder.write("short"));
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("3 needed"));
}
