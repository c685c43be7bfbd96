//! The vertical chute through the command line (docs/model.md Sec. 12):
//! the shipped scene's `check`, `steady` and `run`, the plug in the file's
//! attributes, a jammed chute's diagnosis (exit 3) and every new field's
//! bad input refused with exit 2 and a message naming the field.

use hdf5::types::VarLenUnicode;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{rodflow, temp_dir};

fn scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/scenes/chute.json")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The scene with `edit` applied to its JSON, written to `dir`.
fn edited(dir: &Path, edit: impl FnOnce(&mut Value)) -> PathBuf {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(scene()).unwrap()).unwrap();
    edit(&mut v);
    let path = dir.join("edited.json");
    std::fs::write(&path, v.to_string()).unwrap();
    path
}

fn real_attr(g: &hdf5::Group, name: &str) -> f64 {
    g.attr(name)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .read_scalar()
        .unwrap()
}

#[test]
fn check_prints_the_chute_and_its_plug() {
    let dir = temp_dir("chute-check");
    let o = rodflow(&["check", scene().to_str().unwrap()], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("  chute: h = 7.600000e-2 m (40.000000 grain diameters)"),
        "{text}"
    );
    assert!(
        text.contains("plug (bulk orientation): stress ratio below"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `rodflow steady` writes the chute with its plug: the geometry, the
/// static zone's edges symmetric about the centre, its width, how its
/// orientation was obtained; the velocity even about the centre and
/// uniform over the plug; the summary line names the plug.
#[test]
fn steady_writes_the_plug() {
    let dir = temp_dir("chute-steady");
    let out = dir.join("chute.h5");
    let o = rodflow(
        &[
            "steady",
            scene().to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let line = stdout(&o);
    assert!(
        line.contains("plug velocity") && line.contains("plug width"),
        "{line}"
    );
    assert!(!line.contains("surface velocity"), "{line}");
    let f = hdf5::File::open(&out).unwrap();
    let s = f.group("steady").unwrap();
    let geometry: VarLenUnicode = s.attr("geometry").unwrap().read_scalar().unwrap();
    assert_eq!(geometry.as_str(), "chute");
    let w = 40.0 * 0.0019;
    let (start, end) = (
        real_attr(&s, "static_zone_start_m"),
        real_attr(&s, "static_zone_end_m"),
    );
    let width = real_attr(&s, "static_zone_width_m");
    assert!(0.0 < start && start < end && end < w, "{start} {end}");
    assert!(
        (start + end - w).abs() < 1e-12 * w,
        "centred: {start} {end}"
    );
    assert!((width - (end - start)).abs() < 1e-15 * w);
    let rule: VarLenUnicode = s
        .attr("static_zone_orientation")
        .unwrap()
        .read_scalar()
        .unwrap();
    assert!(rule.as_str().contains("Eq. (12.8)"), "{}", rule.as_str());
    let y: Vec<f64> = s.dataset("y").unwrap().read_raw().unwrap();
    let v: Vec<f64> = s.dataset("v").unwrap().read_raw().unwrap();
    let n = v.len() - 1;
    let top = v.iter().copied().fold(0.0, f64::max);
    for i in 0..=n {
        assert!((v[i] - v[n - i]).abs() <= 1e-12 * top, "v at {i}");
    }
    let plug: Vec<f64> = y
        .iter()
        .zip(&v)
        .filter(|(&y, _)| y > start + 1e-9 && y < end - 1e-9)
        .map(|(_, &v)| v)
        .collect();
    assert!(plug.len() > 10);
    assert!(plug.iter().all(|&x| x == plug[0]), "rigid plug");
    assert_eq!(plug[0], top, "the plug is the fastest");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `rodflow run` on the scene (on 50 cells, to 20 s) writes its history
/// with the admissibility checks of every snapshot passed.
#[test]
fn run_writes_the_history() {
    let dir = temp_dir("chute-run");
    let scenario = edited(&dir, |v| {
        v["numerics"] = json!({ "cells": 50 });
        v["transient"] = json!({ "t_end_s": 20 });
    });
    let out = dir.join("run.h5");
    let o = rodflow(
        &[
            "run",
            scenario.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--quiet",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let f = hdf5::File::open(&out).unwrap();
    let t = f.group("transient").unwrap();
    let v: Vec<f64> = t.dataset("v").unwrap().read_raw().unwrap();
    assert!(v.iter().all(|x| x.is_finite()));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A wall stress whose friction holds the grains' weight across the whole
/// width: nothing flows, a diagnosis (exit 3), no file.
#[test]
fn a_jammed_chute_exits_3() {
    let dir = temp_dir("chute-jammed");
    let scenario = edited(&dir, |v| v["geometry"]["normal_stress_pa"] = json!(1e6));
    let out = dir.join("never.h5");
    let o = rodflow(
        &[
            "steady",
            scenario.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ],
        &dir,
    );
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{msg}");
    assert!(msg.contains("static") && msg.contains("jammed"), "{msg}");
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Sensitivities are refused for a chute (exit 2), with the reason.
#[test]
fn sensitivities_are_refused_for_a_chute() {
    let dir = temp_dir("chute-sensitivities");
    let out = dir.join("never.h5");
    let o = rodflow(
        &[
            "steady",
            scene().to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--sensitivities",
            "orientation.alpha_bar",
        ],
        &dir,
    );
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(msg.contains("not available for a chute"), "{msg}");
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An edit of a scenario's JSON.
type Edit = Box<dyn Fn(&mut Value)>;

/// Every field a chute reads, given badly: exit 2 and the field named.
#[test]
fn bad_chute_input_exits_2_naming_the_field() {
    let dir = temp_dir("chute-invalid");
    let cases: Vec<(&str, Edit)> = vec![
        (
            "geometry.normal_stress_pa",
            Box::new(|v| {
                v["geometry"]
                    .as_object_mut()
                    .unwrap()
                    .remove("normal_stress_pa");
            }),
        ),
        (
            "geometry.normal_stress_pa",
            Box::new(|v| v["geometry"]["normal_stress_pa"] = json!(-6000)),
        ),
        (
            "geometry.normal_stress_pa",
            Box::new(|v| v["geometry"]["normal_stress_pa"] = json!(0)),
        ),
        (
            "geometry.normal_stress_pa",
            Box::new(|v| v["geometry"]["normal_stress_pa"] = json!("NaN")),
        ),
        (
            "geometry.height_diameters",
            Box::new(|v| v["geometry"]["width_diameters"] = json!(0)),
        ),
        (
            "geometry.height_m",
            Box::new(|v| {
                let g = v["geometry"].as_object_mut().unwrap();
                g.remove("width_diameters");
                g.insert("width_m".into(), json!(-0.076));
            }),
        ),
        (
            "geometry.slope_deg",
            Box::new(|v| v["geometry"]["slope_deg"] = json!(30)),
        ),
        (
            "geometry.top_wall_speed_m_s",
            Box::new(|v| v["geometry"]["top_wall_speed_m_s"] = json!(0.1)),
        ),
        (
            "geometry.top_wall_shear_stress_pa",
            Box::new(|v| v["geometry"]["top_wall_shear_stress_pa"] = json!(10)),
        ),
        (
            "orientation.top_wall.nu_bar_s",
            Box::new(|v| {
                v["orientation"]["top_wall"] = json!({ "nu_bar_s": -1, "tensor": "flat" })
            }),
        ),
        (
            "orientation.top_wall.tensor",
            Box::new(|v| v["orientation"]["top_wall"] = json!({ "nu_bar_s": 0.05 })),
        ),
    ];
    for (field, edit) in cases {
        let scenario = edited(&dir, edit);
        let out = dir.join("never.h5");
        let o = rodflow(
            &[
                "steady",
                scenario.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
            ],
            &dir,
        );
        let msg = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{field}: {msg}");
        assert!(msg.contains(field), "message should name {field}: {msg}");
        assert!(!out.exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
