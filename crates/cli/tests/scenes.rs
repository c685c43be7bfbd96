//! The shipped scene examples (`scenarios/scenes/`) end to end: each one is
//! valid, `rodflow steady` and `rodflow run` write the datasets the scene
//! has and no others, and the answers carry the physics the scene names.

use std::path::{Path, PathBuf};

mod common;
use common::{read, rodflow, temp_dir};

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/scenes")
        .join(format!("{name}.json"))
}

/// Run `rodflow <command>` on a scene into `out`, expecting exit code `code`.
fn command(command: &str, name: &str, out: &Path, code: i32) {
    let dir = out.parent().unwrap();
    let o = rodflow(
        &[
            command,
            scene(name).to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--quiet",
        ],
        dir,
    );
    assert_eq!(
        o.status.code(),
        Some(code),
        "{command} {name}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn names(group: &hdf5::Group) -> Vec<String> {
    let mut n = group.member_names().unwrap();
    n.sort();
    n
}

const SCENES: [&str; 13] = [
    "homogeneous-simple-shear",
    "homogeneous-shear-reversal",
    "homogeneous-uniaxial-extension",
    "homogeneous-jeffery-orbit",
    "incline-coupled",
    "incline-isotropic",
    "incline-flow-only",
    "incline-prescribed-bagnold",
    "incline-no-diffusion",
    "couette-two-walls",
    "couette-shear-reversal",
    "chute",
    "annular",
];

#[test]
fn every_scene_example_is_valid() {
    let dir = temp_dir("scenes-check");
    for name in SCENES {
        let o = rodflow(&["check", scene(name).to_str().unwrap()], &dir);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

#[test]
fn flow_only_scene_has_no_orientation_and_the_isotropic_one_its_velocity() {
    let dir = temp_dir("scenes-flow-only");
    let only = dir.join("only.h5");
    let iso = dir.join("iso.h5");
    command("run", "incline-flow-only", &only, 0);
    command("steady", "incline-isotropic", &iso, 0);
    let f = hdf5::File::open(&only).unwrap();
    let t = f.group("transient").unwrap();
    for absent in ["A", "theta", "nematic_order", "ordering"] {
        assert!(!names(&t).contains(&absent.to_owned()), "{absent} written");
    }
    assert!(!names(&f.group("steady").unwrap()).contains(&"A".to_owned()));
    // η = 0 either way: the flow-only velocity is the isotropic scene's
    // (which also evolves the orientation, without feeding it back).
    let g = hdf5::File::open(&iso).unwrap();
    let (a, b) = (read(&f, "steady/v"), read(&g, "steady/v"));
    let top = b[b.len() - 1];
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() <= 1e-12 * top, "{x} vs {y}");
    }
    // The transient's end state is steady to its tolerance (1e-6 rtol).
    let v_end = read(&f, "transient/v");
    let n = a.len();
    let last = &v_end[v_end.len() - n..];
    for (x, y) in last.iter().zip(&a) {
        assert!((x - y).abs() <= 1e-5 * top, "{x} vs {y}");
    }
}

#[test]
fn homogeneous_scenes_are_single_points_with_the_exact_answers() {
    let dir = temp_dir("scenes-homogeneous");
    // Uniaxial extension, λ = 1, ψ = 0, from I/3: A_xx = 1/(1 + 2 e^{−3 ε̇ t}).
    let ext = dir.join("ext.h5");
    command("run", "homogeneous-uniaxial-extension", &ext, 0);
    let f = hdf5::File::open(&ext).unwrap();
    let t = f.group("transient").unwrap();
    assert_eq!(
        names(&t),
        [
            "A",
            "i",
            "j",
            "nematic_order",
            "ordering",
            "steps",
            "theta",
            "time",
            "y"
        ]
    );
    assert_eq!(read(&f, "transient/y"), [0.0]);
    let time = read(&f, "transient/time");
    let a = read(&f, "transient/A");
    for (k, &tk) in time.iter().enumerate() {
        let exact = 1.0 / (1.0 + 2.0 * (-3.0 * tk).exp());
        // rtol 1e-8 of the scenario, with atol 1e-11: a global error far below 1e-6.
        assert!(
            (a[9 * k] - exact).abs() < 1e-6,
            "t = {tk}: {} vs {exact}",
            a[9 * k]
        );
    }
    // The Jeffery orbit never settles: the steady command says so (exit 3);
    // the run reaches t_end with the tensor's half period T/2 = π (r_e + 1/r_e)
    // (λ = 0.8: r_e = 3), read from the sign changes of A_xy (every T/4).
    command(
        "steady",
        "homogeneous-jeffery-orbit",
        &dir.join("j-steady.h5"),
        3,
    );
    let jef = dir.join("jeffery.h5");
    command("run", "homogeneous-jeffery-orbit", &jef, 0);
    let f = hdf5::File::open(&jef).unwrap();
    let time = read(&f, "transient/time");
    let a = read(&f, "transient/A");
    let axy: Vec<f64> = (0..time.len()).map(|k| a[9 * k + 1]).collect();
    let crossings: Vec<f64> = (1..time.len())
        .filter(|&k| axy[k - 1].signum() != axy[k].signum())
        .map(|k| {
            let (t0, t1, x0, x1) = (time[k - 1], time[k], axy[k - 1], axy[k]);
            t0 - x0 * (t1 - t0) / (x1 - x0)
        })
        .collect();
    // 70 s is 3.3 periods of T = 20.9 s: 13 sign changes.
    assert!(crossings.len() >= 12, "{} crossings", crossings.len());
    // Two crossings apart is half a period; linear interpolation between
    // snapshots 0.25 s apart errs by O(Δt² A''/A') per crossing, ~1e-3 s.
    let quarter = std::f64::consts::PI * (3.0 + 1.0 / 3.0) / 2.0;
    let measured = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    assert!(
        (measured / quarter - 1.0).abs() < 1e-4,
        "T/4 measured {measured}, Jeffery {quarter}"
    );
}

#[test]
fn couette_with_two_walls_meets_the_wall_speed_with_two_layers() {
    let dir = temp_dir("scenes-couette");
    let out = dir.join("couette.h5");
    command("run", "couette-two-walls", &out, 0);
    let f = hdf5::File::open(&out).unwrap();
    assert_eq!(
        f.group("steady")
            .unwrap()
            .attr("geometry")
            .unwrap()
            .read_scalar::<hdf5::types::VarLenUnicode>()
            .unwrap()
            .as_str(),
        "couette"
    );
    let v = read(&f, "steady/v");
    assert!(
        (v[v.len() - 1] - 0.5).abs() < 1e-9,
        "top {}",
        v[v.len() - 1]
    );
    let tau: f64 = f
        .group("steady")
        .unwrap()
        .attr("top_shear_stress_pa")
        .unwrap()
        .read_scalar()
        .unwrap();
    assert!(tau > 0.0 && tau < 100.0, "τ = {tau} Pa under P = 100 Pa");
    // Different walls, different layers: a flat bed orders the grains more
    // than the isotropic top wall, so a_3 at the bed exceeds a_3 at the top.
    let a3 = read(&f, "steady/nematic_order");
    assert!(
        a3[0] > a3[a3.len() - 1] + 0.01,
        "{} vs {}",
        a3[0],
        a3[a3.len() - 1]
    );
}

#[test]
fn a_shear_reversal_runs_to_the_mirrored_state_and_has_no_steady_solve() {
    let dir = temp_dir("scenes-reversal");
    // The steady solver refuses a drive that changes in time (exit 2).
    let o = rodflow(
        &[
            "steady",
            scene("homogeneous-shear-reversal").to_str().unwrap(),
            "-o",
            "x.h5",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("geometry.rate_scale_schedule"));
    // The run: forward shear to its equilibrium, reversed at 50 s, steady
    // again at the mirrored one (θ → −θ, a_3 unchanged; x → −x maps the law
    // for L onto the law for −L), within ten times the steady tolerance.
    let reversed = dir.join("reversed.h5");
    let forward = dir.join("forward.h5");
    command("run", "homogeneous-shear-reversal", &reversed, 0);
    command("run", "homogeneous-simple-shear", &forward, 0);
    let last =
        |path: &Path, name: &str| *read(&hdf5::File::open(path).unwrap(), name).last().unwrap();
    let (theta_r, theta_f) = (
        last(&reversed, "transient/theta"),
        last(&forward, "transient/theta"),
    );
    assert!(
        (theta_r + theta_f).abs() < 1e-3,
        "θ {theta_r} vs {theta_f} (degree)"
    );
    let (a3_r, a3_f) = (
        last(&reversed, "transient/nematic_order"),
        last(&forward, "transient/nematic_order"),
    );
    assert!((a3_r - a3_f).abs() < 1e-5, "a_3 {a3_r} vs {a3_f}");
    let times = read(&hdf5::File::open(&reversed).unwrap(), "transient/time");
    assert!(
        *times.last().unwrap() > 50.0,
        "steady only after the reversal"
    );
}

#[test]
fn a_couette_reversal_runs_end_to_end_with_its_history_and_has_no_steady_solve() {
    let dir = temp_dir("scenes-couette-reversal");
    let o = rodflow(
        &[
            "steady",
            scene("couette-shear-reversal").to_str().unwrap(),
            "-o",
            "x.h5",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("geometry.drive_scale_schedule"));
    let o = rodflow(
        &["check", scene("couette-shear-reversal").to_str().unwrap()],
        &dir,
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains(
        "drive: the driven wall's speed or stress times s(t) = [1.0, -1.0] at t = [20.0, 20.0] s"
    ));
    let out = dir.join("reversal.h5");
    command("run", "couette-shear-reversal", &out, 0);
    let f = hdf5::File::open(&out).unwrap();
    let status: hdf5::types::VarLenUnicode = f.attr("status").unwrap().read_scalar().unwrap();
    assert_eq!(status.as_str(), "steady");
    // The steps table holds the drive: the top wall at +U up to the step
    // that ends at 20 s (the law before the reversal holds up to it), at −U
    // after it, and the run steady only after the reversal.
    let time = read(&f, "transient/steps/time");
    let top = read(&f, "transient/steps/surface_velocity");
    for (t, u) in time.iter().zip(&top) {
        let expected = if *t <= 20.0 { 0.5 } else { -0.5 };
        assert_eq!(*u, expected, "top wall at t = {t} s");
    }
    assert!(time.contains(&20.0), "a step ends at the reversal");
    assert!(*time.last().unwrap() > 20.0);
    // The end state: the mirror image of the forward steady state (θ → −θ)
    // of the same cell without the reversal.
    let forward = dir.join("forward.h5");
    command("run", "couette-two-walls", &forward, 0);
    let g = hdf5::File::open(&forward).unwrap();
    let n = read(&f, "transient/y").len();
    let mid = |file: &hdf5::File| {
        let theta = read(file, "transient/theta");
        theta[theta.len() - n + n / 2]
    };
    let (theta_r, theta_f) = (mid(&f), mid(&g));
    assert!(theta_f > 1.0, "forward mid-gap θ = {theta_f}°");
    assert!(
        (theta_r + theta_f).abs() < 1e-3,
        "mid-gap θ {theta_r}° reversed vs {theta_f}° forward"
    );
    // Invariants at every snapshot of the history: unit trace (the in-plane
    // unknowns make it exact to round-off) and a positive semi-definite A,
    // through the counter-rotation too (its smallest eigenvalue, 4.7e-3 on
    // this run, stays clear of 0).
    let a = read(&f, "transient/A");
    for m in a.chunks(9) {
        let t = m[0] + m[4] + m[8];
        assert!((t - 1.0).abs() < 1e-12, "trace {t}");
        let tensor =
            rodflow::orientation::SymTensor::from_components([m[0], m[4], m[8], m[1], m[2], m[5]]);
        let smallest = tensor.to_matrix().symmetric_eigenvalues().min();
        assert!(smallest >= 0.0, "smallest eigenvalue {smallest}");
    }
    // No /steady: the steady solver shears forwards only.
    assert!(!names(&f.group("/").unwrap()).contains(&"steady".to_owned()));
}

/// One edit of a scene: a JSON pointer and its new value (`None` removes it).
type Edit<'a> = (&'a str, Option<serde_json::Value>);

/// The annular scene with `edits` applied, written to `dir/name`.
fn annular_edited(dir: &Path, name: &str, edits: &[Edit]) -> PathBuf {
    let text = std::fs::read_to_string(scene("annular")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for (pointer, value) in edits {
        let (parent, key) = pointer.rsplit_once('/').unwrap();
        let object = v.pointer_mut(parent).unwrap().as_object_mut().unwrap();
        match value {
            Some(x) => {
                object.insert(key.to_owned(), x.clone());
            }
            None => {
                object.remove(key);
            }
        }
    }
    let path = dir.join(name);
    std::fs::write(&path, v.to_string()).unwrap();
    path
}

#[test]
fn annular_scene_turns_its_inner_wall_with_an_admissible_orientation() {
    let dir = temp_dir("scenes-annular");
    let o = rodflow(&["check", scene("annular").to_str().unwrap()], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}");
    // R_o = R_i + 30 d = 0.1 + 0.057 m; Ce = ρ U² (R_o² − R_i²)/(2 R_i² P)
    // = 1500 · 0.02² · (0.157² − 0.1²)/(2 · 0.01 · 100) = 4.395e-3.
    assert!(
        text.contains("R_i = 1.000000e-1 m, R_o = 1.570000e-1 m"),
        "{text}"
    );
    assert!(text.contains("Ce = 4.395e-3"), "{text}");
    let out = dir.join("annular.h5");
    command("steady", "annular", &out, 0);
    let f = hdf5::File::open(&out).unwrap();
    let g = f.group("steady").unwrap();
    let attr = |name: &str| g.attr(name).unwrap().read_scalar::<f64>().unwrap();
    assert_eq!(attr("outer_radius_m"), 0.157);
    assert!((attr("inner_radius_m") - 0.1).abs() < 1e-15);
    let r = read(&f, "steady/r");
    let units: hdf5::types::VarLenUnicode = f
        .dataset("steady/r")
        .unwrap()
        .attr("units")
        .unwrap()
        .read_scalar()
        .unwrap();
    assert_eq!(units.as_str(), "m");
    assert_eq!(r[0], 0.157);
    assert!((r[r.len() - 1] - 0.1).abs() < 1e-15);
    // The inner wall at its speed (the secant's tolerance 1e-11 in ln v),
    // the outer wall fixed.
    let v = read(&f, "steady/v");
    assert_eq!(v[0], 0.0);
    assert!(
        (v[v.len() - 1] / 0.02 - 1.0).abs() < 1e-10,
        "{}",
        v[v.len() - 1]
    );
    assert!(attr("top_shear_stress_pa") > 0.0);
    // Invariants: unit trace and a positive semi-definite A at every node.
    let a = read(&f, "steady/A");
    for m in a.chunks(9) {
        let t = m[0] + m[4] + m[8];
        assert!((t - 1.0).abs() < 1e-12, "trace {t}");
        let tensor =
            rodflow::orientation::SymTensor::from_components([m[0], m[4], m[8], m[1], m[2], m[5]]);
        assert!(
            (m[1] - m[3]).abs() < 1e-15 && (m[2] - m[6]).abs() < 1e-15,
            "symmetric"
        );
        let smallest = tensor.to_matrix().symmetric_eigenvalues().min();
        assert!(smallest >= -1e-12, "smallest eigenvalue {smallest}");
    }
    // A slower wall (0.01 m/s, exit 3 before the static zone was solved:
    // the secant's iterates met static outer faces) runs; its whole gap
    // still flows (τ_i ≈ 8.56 Pa), so no yield radius is written.
    let slow = annular_edited(
        &dir,
        "slow.json",
        &[("/geometry/inner_wall_speed_m_s", Some(0.01.into()))],
    );
    let slow_out = dir.join("slow.h5");
    let o = rodflow(
        &[
            "steady",
            slow.to_str().unwrap(),
            "-o",
            slow_out.to_str().unwrap(),
        ],
        &dir,
    );
    let msg = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{msg}");
    let f = hdf5::File::open(&slow_out).unwrap();
    let g = f.group("steady").unwrap();
    let v_slow = read(&f, "steady/v");
    assert!((v_slow[v_slow.len() - 1] / 0.01 - 1.0).abs() < 1e-10);
    assert!(g.attr("yield_radius_m").is_err(), "the whole gap flows");
    assert_eq!(
        g.attr("static_zone_width_m")
            .unwrap()
            .read_scalar::<f64>()
            .unwrap(),
        0.0
    );
    // With the isotropic stress (η = 0) a wall at 0.003 m/s leaves a static
    // zone: check's isotropic estimate (the orientation-free solve on the
    // same grid) and the steady run's yield radius agree, to the secant's
    // tolerance on τ_i (1e-11 in ln v; v grows like τ_i^k, k of a few units,
    // and r_c ∝ τ_i^½), and the summary line prints it.
    let iso = annular_edited(
        &dir,
        "slow-iso.json",
        &[
            ("/geometry/inner_wall_speed_m_s", Some(0.003.into())),
            ("/rheology/eta", Some(0.into())),
        ],
    );
    let o = rodflow(&["check", iso.to_str().unwrap()], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}");
    let estimate: f64 = text
        .lines()
        .find_map(|l| {
            l.trim()
                .strip_prefix("yield radius r_c (isotropic stress): ")
        })
        .and_then(|rest| rest.split(' ').next())
        .unwrap_or_else(|| panic!("{text}"))
        .parse()
        .unwrap();
    assert!(text.contains("inner wall stress tau_i (isotropic stress, at the wall speed)"));
    assert!(text.contains("m, static outside it"), "{text}");
    let iso_out = dir.join("slow-iso.h5");
    let o = rodflow(
        &[
            "steady",
            iso.to_str().unwrap(),
            "-o",
            iso_out.to_str().unwrap(),
        ],
        &dir,
    );
    let line = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{line}");
    assert!(line.contains("yield radius r_c 1.4780e-1 m"), "{line}");
    let f = hdf5::File::open(&iso_out).unwrap();
    let g = f.group("steady").unwrap();
    let r_c = g
        .attr("yield_radius_m")
        .unwrap()
        .read_scalar::<f64>()
        .unwrap();
    let end = g
        .attr("static_zone_end_m")
        .unwrap()
        .read_scalar::<f64>()
        .unwrap();
    println!("r_c = {r_c:.12} m, check's estimate {estimate:.6e} m");
    assert!((r_c - estimate).abs() <= 1e-6 * r_c, "{r_c} vs {estimate}");
    assert!((r_c - (0.157 - end)).abs() < 1e-15, "r_c = R_o − y_c");
    // No shear outside r_c, and the outer wall at rest with the zone.
    let rates = read(&f, "steady/shear_rate");
    let faces = read(&f, "steady/y_face");
    for (s, y) in rates.iter().zip(&faces) {
        if *y < end {
            assert_eq!(*s, 0.0, "at y = {y}");
        }
    }
    let v_iso = read(&f, "steady/v");
    assert_eq!(v_iso[0], 0.0);
    // A gap static at every face: τ_i = 1 Pa with η = 0 puts r_c =
    // 0.1 (√2 · 1/(1 · 0.1 · 100))^½ = 0.0376 m inside R_i. A diagnosis
    // (exit 3) at the face nearest to yielding, the inner one: half a
    // cell from R_i = 0.1 m (the scene's grid is clustered at the walls, its
    // cells there below 1e-4 m), printed to four digits as 0.1000; no file.
    let jammed = annular_edited(
        &dir,
        "jammed.json",
        &[
            ("/geometry/inner_wall_speed_m_s", None),
            ("/geometry/inner_wall_shear_stress_pa", Some(1.into())),
            ("/rheology/eta", Some(0.into())),
        ],
    );
    let never = dir.join("never.h5");
    let o = rodflow(
        &[
            "steady",
            jammed.to_str().unwrap(),
            "-o",
            never.to_str().unwrap(),
        ],
        &dir,
    );
    let msg = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{msg}");
    assert!(
        msg.contains("at r = 0.1000 m ((R_o − r)/h = 0.99")
            && msg.contains("the whole gap is static"),
        "{msg}"
    );
    assert!(!never.exists());
    // Driven at a stress, check prints the yield radii. The isotropic one is
    // R_i (√2 τ_i/(φ μ_s P))^½ = 0.1 (√2 · 14/(1 · 0.1 · 100))^½ = 0.1407089 m,
    // inside R_o: the isotropic law would be static outside it.
    let stress = annular_edited(
        &dir,
        "stress.json",
        &[
            ("/geometry/inner_wall_speed_m_s", None),
            ("/geometry/inner_wall_shear_stress_pa", Some(14.into())),
        ],
    );
    let o = rodflow(&["check", stress.to_str().unwrap()], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}");
    assert!(
        text.contains("yield radius r_c (isotropic stress): 1.407089e-1 m, static outside it"),
        "{text}"
    );
    assert!(
        text.contains("yield radius r_c (bulk orientation): "),
        "{text}"
    );
    // The start from rest ends at the steady solution, within 10 × the run's
    // steady tolerance (1e-6), as the plane scenes (tests/scenes.rs).
    let run = dir.join("run.h5");
    command("run", "annular", &run, 0);
    let t = read(&hdf5::File::open(&run).unwrap(), "transient/v");
    let last = &t[t.len() - v.len()..];
    for (x, y) in last.iter().zip(&v) {
        assert!((x - y).abs() <= 1e-5 * 0.02, "{x} vs {y}");
    }
}

#[test]
fn annular_bad_input_exits_2_naming_the_field() {
    use serde_json::json;
    let dir = temp_dir("scenes-annular-invalid");
    let cases: Vec<(&str, Vec<Edit>)> = vec![
        (
            "geometry.inner_radius_m",
            vec![("/geometry/inner_radius_m", Some(json!(-0.1)))],
        ),
        (
            "geometry.inner_radius_m",
            vec![("/geometry/inner_radius_m", Some(json!(0)))],
        ),
        (
            "geometry.inner_radius_m",
            vec![("/geometry/inner_radius_m", None)],
        ),
        (
            "geometry.inner_radius_m",
            vec![("/geometry/inner_radius_m", Some(json!(1e-9)))],
        ),
        (
            "geometry.inner_wall_speed_m_s",
            vec![("/geometry/inner_wall_speed_m_s", Some(json!(-0.02)))],
        ),
        (
            "geometry.inner_wall_shear_stress_pa",
            vec![
                ("/geometry/inner_wall_speed_m_s", None),
                ("/geometry/inner_wall_shear_stress_pa", Some(json!(0))),
            ],
        ),
        (
            "geometry.inner_wall_speed_m_s",
            vec![("/geometry/inner_wall_shear_stress_pa", Some(json!(14)))],
        ),
        (
            "geometry.inner_wall_speed_m_s",
            vec![("/geometry/inner_wall_speed_m_s", None)],
        ),
        (
            "geometry.normal_stress_pa",
            vec![("/geometry/normal_stress_pa", Some(json!(-100)))],
        ),
        (
            "geometry.normal_stress_pa",
            vec![("/geometry/normal_stress_pa", None)],
        ),
        (
            "orientation.top_wall",
            vec![("/orientation/top_wall", None)],
        ),
        (
            "geometry.top_wall_speed_m_s",
            vec![("/geometry/top_wall_speed_m_s", Some(json!(0.02)))],
        ),
        (
            "geometry.slope_deg",
            vec![("/geometry/slope_deg", Some(json!(30)))],
        ),
    ];
    for (k, (field, edits)) in cases.iter().enumerate() {
        let path = annular_edited(&dir, &format!("bad-{k}.json"), edits);
        let never = dir.join("never.h5");
        let o = rodflow(
            &[
                "steady",
                path.to_str().unwrap(),
                "-o",
                never.to_str().unwrap(),
            ],
            &dir,
        );
        let msg = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{field}: {msg}");
        assert!(msg.contains(field), "{field}: {msg}");
        assert!(!never.exists());
    }
    // The annular fields in a Couette cell are refused too.
    let couette = std::fs::read_to_string(scene("couette-two-walls")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&couette).unwrap();
    v["geometry"]["inner_radius_m"] = json!(0.1);
    let path = dir.join("couette-radius.json");
    std::fs::write(&path, v.to_string()).unwrap();
    let o = rodflow(&["check", path.to_str().unwrap()], &dir);
    let msg = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(msg.contains("geometry.inner_radius_m"), "{msg}");
}
