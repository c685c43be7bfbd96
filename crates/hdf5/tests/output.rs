//! The HDF5 writer: layout, attributes, atomic publication, no clobbering.

use hdf5::types::VarLenUnicode;
use orientation::SymTensor;
use rodflow_hdf5::dimensions::{is_attached, is_scale};
use rodflow_hdf5::{write_steady, OutputError, SteadyProfiles};
use std::path::PathBuf;

fn temp_path(tag: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    std::env::temp_dir().join(format!(
        "rodflow-io-{tag}-{}-{nanos}.h5",
        std::process::id()
    ))
}

fn profiles(n: usize) -> SteadyProfiles {
    let h = 0.2;
    let heights_m: Vec<f64> = (0..n).map(|i| h * i as f64 / (n - 1) as f64).collect();
    let face_heights_m = heights_m.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let mut orientation = vec![SymTensor::isotropic(); n];
    orientation[n - 1] = SymTensor::from_components([0.6, 0.2, 0.2, 0.1, 0.0, 0.0]);
    SteadyProfiles {
        geometry: "incline".to_owned(),
        top_shear_stress_pa: Some(0.0),
        velocity_m_s: heights_m.iter().map(|y| 2.0 * y).collect(),
        pressure_pa: heights_m.iter().map(|y| 10.0 * (h - y)).collect(),
        heights_m,
        outer_radius_m: None,
        orientation,
        face_heights_m,
        shear_rate_per_s: vec![2.0; n - 1],
        inertia_number: vec![1e-3; n - 1],
        iterations: 4,
        admissibility: None,
        error_estimate: None,
        sensitivities: Vec::new(),
        last_update: 1e-12,
        static_zone: None,
    }
}

fn string_attr(loc: &hdf5::Location, name: &str) -> String {
    let v: VarLenUnicode = loc.attr(name).unwrap().read_scalar().unwrap();
    v.as_str().to_owned()
}

#[test]
fn layout_units_and_coordinates() {
    let path = temp_path("layout");
    let n = 5;
    write_steady(&path, "{\"name\": \"x\"}", &profiles(n), None, false).unwrap();
    let file = hdf5::File::open(&path).unwrap();
    assert_eq!(string_attr(&file, "scenario"), "{\"name\": \"x\"}");
    assert_eq!(string_attr(&file, "status"), "steady");
    assert_eq!(
        string_attr(&file, "rodflow_version"),
        env!("CARGO_PKG_VERSION")
    );
    let g = file.group("steady").unwrap();
    let expect = [
        ("y", vec![n], "m", "y"),
        ("y_bar", vec![n], "1", "y"),
        ("v", vec![n], "m/s", "y"),
        ("p", vec![n], "Pa", "y"),
        ("A", vec![n, 3, 3], "1", "y"),
        ("theta", vec![n], "degree", "y"),
        ("nematic_order", vec![n], "1", "y"),
        ("ordering", vec![n], "1", "y"),
        ("eigenvalues", vec![n, 3], "1", "y"),
        ("y_face", vec![n - 1], "m", "y_face"),
        ("shear_rate", vec![n - 1], "1/s", "y_face"),
        ("inertia_number", vec![n - 1], "1", "y_face"),
    ];
    for (name, shape, units, coords) in expect {
        let ds = g.dataset(name).unwrap();
        assert_eq!(ds.shape(), shape, "{name}");
        assert_eq!(string_attr(&ds, "units"), units, "{name}");
        assert_eq!(string_attr(&ds, "coordinates"), coords, "{name}");
        assert!(!string_attr(&ds, "long_name").is_empty(), "{name}");
    }
    let y_bar: Vec<f64> = g.dataset("y_bar").unwrap().read_raw().unwrap();
    assert_eq!(y_bar.first().copied(), Some(0.0));
    assert_eq!(y_bar.last().copied(), Some(1.0));
    let a: Vec<f64> = g.dataset("A").unwrap().read_raw().unwrap();
    let last = &a[9 * (n - 1)..];
    assert_eq!(last, &[0.6, 0.1, 0.0, 0.1, 0.2, 0.0, 0.0, 0.0, 0.2]);
    // Isotropic nodes have no preferred direction: θ is NaN there, and said so.
    let theta_ds = g.dataset("theta").unwrap();
    let theta: Vec<f64> = theta_ds.read_raw().unwrap();
    assert!(theta[0].is_nan() && theta[n - 1].is_finite());
    assert!(string_attr(&theta_ds, "comment").contains("NaN"));
    let iters: u64 = g.attr("newton_iterations").unwrap().read_scalar().unwrap();
    assert_eq!(iters, 4);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn every_dataset_has_its_dimension_scales_in_order() {
    let path = temp_path("dimensions");
    let n = 5;
    write_steady(&path, "{}", &profiles(n), None, false).unwrap();
    let file = hdf5::File::open(&path).unwrap();
    let g = file.group("steady").unwrap();
    for (scale, len) in [("y", n), ("y_face", n - 1), ("i", 3), ("j", 3)] {
        let ds = g.dataset(scale).unwrap();
        assert!(is_scale(&ds).unwrap(), "{scale}");
        assert_eq!(ds.shape(), [len], "{scale}");
    }
    let labels: Vec<VarLenUnicode> = g.dataset("i").unwrap().read_raw().unwrap();
    let labels: Vec<&str> = labels.iter().map(|l| l.as_str()).collect();
    assert_eq!(labels, ["x", "y", "z"]);
    let index: Vec<i32> = g.dataset("eigenvalue_index").unwrap().read_raw().unwrap();
    assert_eq!(index, [0, 1, 2]);
    let node: &[&str] = &["y"];
    let face: &[&str] = &["y_face"];
    let expect: [(&str, &[&str]); 10] = [
        ("y_bar", node),
        ("v", node),
        ("p", node),
        ("A", &["y", "i", "j"]),
        ("theta", node),
        ("nematic_order", node),
        ("ordering", node),
        ("eigenvalues", &["y", "eigenvalue_index"]),
        ("shear_rate", face),
        ("inertia_number", face),
    ];
    let scales = ["y", "y_face", "i", "j", "eigenvalue_index"];
    for (name, dims) in expect {
        let ds = g.dataset(name).unwrap();
        assert!(!is_scale(&ds).unwrap(), "{name}");
        for (index, dim) in dims.iter().enumerate() {
            for other in scales {
                let attached = is_attached(&ds, &g.dataset(other).unwrap(), index).unwrap();
                assert_eq!(attached, other == *dim, "{name} dimension {index}: {other}");
            }
        }
    }
    // The y scale is a plain dataset to h5py readers: the heights, in m.
    let y: Vec<f64> = g.dataset("y").unwrap().read_raw().unwrap();
    assert_eq!(y.last().copied(), Some(0.2));
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn refuses_to_overwrite_without_force() {
    let path = temp_path("force");
    std::fs::write(&path, b"keep me").unwrap();
    let err = write_steady(&path, "{}", &profiles(3), None, false).unwrap_err();
    assert!(matches!(err, OutputError::Exists(_)), "{err}");
    assert_eq!(std::fs::read(&path).unwrap(), b"keep me");
    write_steady(&path, "{}", &profiles(3), None, true).unwrap();
    hdf5::File::open(&path).unwrap().group("steady").unwrap();
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn inconsistent_profiles_write_nothing() {
    // A directory of its own, so that nothing beside the file (a staging
    // file) can hide among other tests' files.
    let dir = std::env::temp_dir().join(format!("rodflow-io-shape-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("out.h5");
    let mut p = profiles(4);
    p.pressure_pa.pop();
    let err = write_steady(&path, "{}", &p, None, false).unwrap_err();
    assert!(matches!(err, OutputError::Shape(_)), "{err}");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "nothing written"
    );
    std::fs::remove_dir(&dir).unwrap();
}

#[test]
fn missing_directory_is_reported() {
    let path = std::env::temp_dir()
        .join("rodflow-no-such-dir-3141")
        .join("out.h5");
    let err = write_steady(&path, "{}", &profiles(3), None, false).unwrap_err();
    assert!(matches!(err, OutputError::NoDirectory(_)), "{err}");
}
