//! Every validation rule of the scenario schema, one test per rule family:
//! each asserts the kind of error and the field it names.

use orientation::WallCondition;
use rodflow::problem::layer;
use rodflow::scenario::ScenarioError;
use rodflow::Scenario;
use serde_json::{json, Value};

const PAPER: &str = include_str!("../../../scenarios/paper/alpha-0.01_nu-0.05.json");

fn base() -> Value {
    serde_json::from_str(PAPER).expect("shipped scenario is JSON")
}

/// The base scenario with the field at `pointer` (e.g. `/orientation/alpha_bar`)
/// set to `value` (`None`: removed).
fn edited(pointer: &str, value: Option<Value>) -> Value {
    let mut v = base();
    let (parent, key) = pointer.rsplit_once('/').expect("pointer has a slash");
    let obj = v
        .pointer_mut(parent)
        .and_then(Value::as_object_mut)
        .expect("parent is an object");
    match value {
        Some(x) => obj.insert(key.to_owned(), x),
        None => obj.remove(key),
    };
    v
}

fn parse(v: &Value) -> Result<Scenario, ScenarioError> {
    Scenario::from_json_str(&v.to_string())
}

/// Assert a range error naming `field`; return its message.
fn invalid(v: &Value, field: &str) -> String {
    match parse(v) {
        Err(e @ ScenarioError::Invalid { .. }) => {
            assert_eq!(e.field(), Some(field), "{e}");
            let msg = e.to_string();
            assert!(msg.starts_with(field), "{msg}");
            msg
        }
        other => panic!("expected a range error on {field}, got {other:?}"),
    }
}

/// Assert that setting `pointer` to `value` is a range error on `field`.
fn rejects(pointer: &str, value: Value, field: &str) -> String {
    invalid(&edited(pointer, Some(value)), field)
}

/// Assert that setting `pointer` to `value` is accepted.
fn accepts(pointer: &str, value: Value) -> Scenario {
    let v = edited(pointer, Some(value.clone()));
    parse(&v).unwrap_or_else(|e| panic!("{pointer} = {value} rejected: {e}"))
}

/// Assert a parse (serde) error naming `field`; return its message.
fn parse_error(text: &str, field: &str) -> String {
    match Scenario::from_json_str(text) {
        Err(e @ ScenarioError::Parse { .. }) => {
            assert_eq!(e.field(), Some(field), "{e}");
            let msg = e.to_string();
            assert!(msg.contains(" line "), "{msg}");
            msg
        }
        other => panic!("expected a parse error at {field}, got {other:?}"),
    }
}

#[test]
fn message_names_field_value_and_range() {
    let msg = rejects(
        "/orientation/alpha_bar",
        json!(-0.01),
        "orientation.alpha_bar",
    );
    assert_eq!(msg, "orientation.alpha_bar = -0.01: must be >= 0");
}

#[test]
fn height_positive_and_exactly_one_form() {
    rejects(
        "/geometry/height_diameters",
        json!(0),
        "geometry.height_diameters",
    );
    rejects(
        "/geometry/height_diameters",
        json!(-5),
        "geometry.height_diameters",
    );
    let mut v = edited("/geometry/height_diameters", None);
    invalid(&v, "geometry.height_m");
    v["geometry"]["height_m"] = json!(0.0);
    invalid(&v, "geometry.height_m");
    v["geometry"]["height_m"] = json!(0.19);
    assert_eq!(layer(&parse(&v).unwrap()).unwrap().height(), 0.19);
    let msg = rejects(
        "/geometry/height_m",
        json!(0.19),
        "geometry.height_diameters",
    );
    assert!(msg.contains("exactly one"), "{msg}");
}

#[test]
fn slope_inside_zero_to_ninety_degrees() {
    for bad in [0.0, 90.0, -5.0, 120.0] {
        let msg = rejects("/geometry/slope_deg", json!(bad), "geometry.slope_deg");
        assert!(msg.contains("(0, 90)"), "{msg}");
    }
    let s = accepts("/geometry/slope_deg", json!(45));
    let model::Geometry::Incline { slope, .. } = layer(&s).unwrap().geometry else {
        panic!("an incline scenario gives an incline");
    };
    assert!((slope - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
}

#[test]
fn non_finite_numbers_rejected() {
    // JSON has no NaN or infinity: a string is a type error, 1e999 out of range.
    let text = PAPER.replace("\"alpha_bar\": 0.01", "\"alpha_bar\": 1e999");
    let msg = parse_error(&text, "orientation.alpha_bar");
    assert!(msg.contains("out of range"), "{msg}");
    let text = PAPER.replace("\"alpha_bar\": 0.01", "\"alpha_bar\": \"NaN\"");
    parse_error(&text, "orientation.alpha_bar");
    // A program that sets a field to NaN or inf is caught by validation.
    let mut s = parse(&base()).unwrap();
    s.geometry.slope_deg = Some(f64::NAN);
    let e = layer(&s).unwrap_err();
    assert_eq!(e.field(), Some("geometry.slope_deg"));
    assert!(e.to_string().contains("finite"), "{e}");
    let mut s = parse(&base()).unwrap();
    s.rheology.as_mut().unwrap().eta = f64::INFINITY;
    assert_eq!(s.validate().unwrap_err().field(), Some("rheology.eta"));
}

/// The anisotropic stress needs `η > −1`: at `η = −1` the shear factor
/// `1 + η (A_xx + A_yy)` vanishes for grains in the shear plane
/// (`A_zz = 0`), beyond it turns negative. Refused at and beyond the bound,
/// accepted just inside; with the isotropic stress `η` is not used.
#[test]
fn anisotropy_keeps_the_shear_factor_positive() {
    for eta in [json!(-1), json!(-1.0000001), json!(-2), json!(-1e6)] {
        let msg = rejects("/rheology/eta", eta.clone(), "rheology.eta");
        assert!(
            msg.starts_with(&format!(
                "rheology.eta = {}: must be > -1: ",
                eta.as_f64().unwrap()
            )),
            "{msg}"
        );
        assert!(msg.contains("1 + η (A_xx + A_yy)"), "{msg}");
        assert!(msg.contains("A_xx + A_yy = 1 − A_zz"), "{msg}");
    }
    let s = accepts("/rheology/eta", json!(-0.9999999));
    assert_eq!(layer(&s).unwrap().rheology.anisotropy.eta, -0.9999999);
    accepts("/rheology/eta", json!(1e6));
    // The isotropic stress sets η = 0, so no bound applies.
    let mut v = edited("/rheology/eta", Some(json!(-2)));
    v["physics"] = json!({"stress": "isotropic"});
    let s = parse(&v).unwrap_or_else(|e| panic!("isotropic with η = -2: {e}"));
    assert_eq!(layer(&s).unwrap().rheology.anisotropy.eta, 0.0);
    // φ <= 0 makes the shear factor non-positive for every A.
    let msg = rejects("/rheology/phi", json!(-1), "rheology.phi");
    assert!(msg.starts_with("rheology.phi = -1: must be > 0: "), "{msg}");
}

#[test]
fn densities_positive_and_packing_at_most_one() {
    rejects(
        "/rheology/solid_density_kg_m3",
        json!(0),
        "rheology.solid_density_kg_m3",
    );
    rejects(
        "/rheology/bulk_density_kg_m3",
        json!(-1),
        "rheology.bulk_density_kg_m3",
    );
    rejects(
        "/rheology/bulk_density_kg_m3",
        json!(0),
        "rheology.bulk_density_kg_m3",
    );
    let msg = rejects(
        "/rheology/bulk_density_kg_m3",
        json!(3000),
        "rheology.bulk_density_kg_m3",
    );
    assert!(msg.contains("packing fraction"), "{msg}");
    rejects("/gravity_m_s2", json!(0), "gravity_m_s2");
}

#[test]
fn grain_lengths_positive_discs_allowed() {
    rejects("/grains/diameter_m", json!(0), "grains.diameter_m");
    rejects("/grains/diameter_m", json!(-0.001), "grains.diameter_m");
    let mut v = base();
    let grains = v["grains"].as_object_mut().unwrap();
    grains.remove("lambda");
    grains.remove("psi");
    grains.insert("length_m".into(), json!(0.0));
    invalid(&v, "grains.length_m");
    // Rods: l = 3.5 d gives r_g = 5/9 and, by Eq. (2.3), λ = 0.79865, ψ = 0.24732
    // (docs/model.md Sec. 2.2: the paper rounds r_g to 0.55, then λ and ψ to 0.8 and 0.25).
    v["grains"]["length_m"] = json!(3.5 * 0.0019);
    let d = parse(&v).unwrap().derived().unwrap();
    assert!((d.shape_factor.unwrap() - 5.0 / 9.0).abs() < 1e-12);
    assert!(
        (d.shape.lambda - 0.798_646).abs() < 1e-6,
        "{}",
        d.shape.lambda
    );
    assert!((d.shape.psi - 0.247_316).abs() < 1e-6, "{}", d.shape.psi);
    // Discs: l < d gives r_g < 0 and λ < 0.
    v["grains"]["length_m"] = json!(0.5 * 0.0019);
    let d = parse(&v).unwrap().derived().unwrap();
    assert!(d.shape_factor.unwrap() < 0.0 && d.shape.lambda < 0.0);
}

#[test]
fn shape_coefficients_in_range_and_one_form() {
    for bad in [1.000001, -1.000001, 1.5] {
        rejects("/grains/lambda", json!(bad), "grains.lambda");
    }
    rejects("/grains/psi", json!(-0.1), "grains.psi");
    accepts("/grains/psi", json!(0.0));
    invalid(&edited("/grains/psi", None), "grains.psi");
    invalid(&edited("/grains/lambda", None), "grains.lambda");
    let msg = rejects("/grains/length_m", json!(0.005), "grains.length_m");
    assert!(msg.contains("either"), "{msg}");
}

#[test]
fn power_law_coefficients() {
    let msg = rejects(
        "/rheology/friction/mu_1",
        json!(0),
        "rheology.friction.mu_1",
    );
    assert!(
        msg.contains("rate-independent") && msg.contains("not unique"),
        "{msg}"
    );
    rejects(
        "/rheology/friction/mu_1",
        json!(-1),
        "rheology.friction.mu_1",
    );
    rejects(
        "/rheology/friction/beta",
        json!(0),
        "rheology.friction.beta",
    );
    rejects(
        "/rheology/friction/mu_s",
        json!(-0.1),
        "rheology.friction.mu_s",
    );
    rejects("/rheology/phi", json!(0), "rheology.phi");
    accepts("/rheology/eta", json!(0.5));
}

#[test]
fn jop_law_coefficients() {
    let jop = |mu_s: f64, mu_2: f64, i_0: f64| {
        edited(
            "/rheology/friction",
            Some(json!({"law": "jop", "mu_s": mu_s, "mu_2": mu_2, "i_0": i_0})),
        )
    };
    let s = parse(&jop(0.38, 0.64, 0.28)).unwrap();
    assert!(matches!(
        layer(&s).unwrap().rheology.friction,
        rheology::Friction::Jop(_)
    ));
    let msg = invalid(&jop(0.38, 0.38, 0.28), "rheology.friction.mu_2");
    assert!(msg.contains("mu_s"), "{msg}");
    invalid(&jop(0.38, 0.2, 0.28), "rheology.friction.mu_2");
    invalid(&jop(0.38, 0.64, 0.0), "rheology.friction.i_0");
    invalid(&jop(-0.1, 0.64, 0.28), "rheology.friction.mu_s");
}

#[test]
fn diffusion_and_jump_coefficients_non_negative_one_form() {
    rejects(
        "/orientation/nu_bar_s",
        json!(-0.01),
        "orientation.nu_bar_s",
    );
    accepts("/orientation/alpha_bar", json!(0));
    let mut v = edited("/orientation/alpha_bar", None);
    invalid(&v, "orientation.alpha_bar");
    v["orientation"]["alpha_m2"] = json!(-1e-6);
    invalid(&v, "orientation.alpha_m2");
    v["orientation"]["alpha_m2"] = json!(1e-4);
    assert_eq!(layer(&parse(&v).unwrap()).unwrap().orientation.alpha, 1e-4);
    rejects("/orientation/alpha_m2", json!(1e-4), "orientation.alpha_m2");
    let mut v = edited("/orientation/nu_bar_s", None);
    invalid(&v, "orientation.nu_bar_s");
    v["orientation"]["nu_m_s"] = json!(-2.0);
    invalid(&v, "orientation.nu_m_s");
    rejects("/orientation/nu_m_s", json!(0.01), "orientation.nu_m_s");
}

#[test]
fn bed_tensor_named_or_admissible() {
    let bed = |b: Value| edited("/orientation/bed", Some(b));
    let s = parse(&bed(json!("isotropic"))).unwrap();
    let expect = orientation::SymTensor::isotropic();
    assert!(
        matches!(layer(&s).unwrap().orientation.bed, WallCondition::Jump { wall, .. } if wall == expect)
    );
    parse(&bed(json!({"xx": 0.6, "yy": 0.2, "zz": 0.2, "xy": 0.1}))).unwrap();
    let msg = invalid(
        &bed(json!({"xx": 0.5, "yy": 0.5, "zz": 0.5})),
        "orientation.bed",
    );
    assert!(msg.contains("trace"), "{msg}");
    let msg = invalid(
        &bed(json!({"xx": 1.2, "yy": -0.2, "zz": 0.0})),
        "orientation.bed",
    );
    assert!(msg.contains("semi-definite"), "{msg}");
    // Unit trace, non-negative diagonal, but an off-diagonal part too large.
    let msg = invalid(
        &bed(json!({"xx": 0.5, "yy": 0.5, "zz": 0.0, "xy": 0.6})),
        "orientation.bed",
    );
    assert!(msg.contains("eigenvalue"), "{msg}");
    let text = bed(json!("rough")).to_string();
    let msg = parse_error(&text, "orientation.bed");
    assert!(msg.contains("flat"), "{msg}");
    let text = bed(json!({"xx": 1, "yy": 0, "zz": 0, "yx": 0})).to_string();
    parse_error(&text, "orientation.bed.yx");
    let text = bed(json!(3)).to_string();
    parse_error(&text, "orientation.bed");
}

#[test]
fn numerics_in_range_and_public() {
    let numerics = |n: Value| edited("/numerics", Some(n));
    invalid(&numerics(json!({"cells": 1})), "numerics.cells");
    invalid(&numerics(json!({"cells": 2_000_000})), "numerics.cells");
    invalid(&numerics(json!({"clustering": 1.5})), "numerics.clustering");
    invalid(
        &numerics(json!({"clustering": -0.1})),
        "numerics.clustering",
    );
    invalid(
        &numerics(json!({"newton_tolerance": 0})),
        "numerics.newton_tolerance",
    );
    invalid(
        &numerics(json!({"max_newton_iterations": 0})),
        "numerics.max_newton_iterations",
    );
    parse_error(
        &numerics(json!({"cells": -3})).to_string(),
        "numerics.cells",
    );
    parse_error(
        &numerics(json!({"cells": 40.5})).to_string(),
        "numerics.cells",
    );
    let mut s = parse(&base()).unwrap();
    assert_eq!(
        (
            s.numerics.cells,
            s.numerics.clustering,
            s.numerics.newton_tolerance,
            s.numerics.max_newton_iterations
        ),
        (400, 0.9, 1e-10, 60)
    );
    assert_eq!(layer(&s).unwrap().grid().cells(), 400);
    s.numerics.cells = 50;
    assert_eq!(layer(&s).unwrap().grid().cells(), 50);
    s.numerics.cells = 1;
    assert_eq!(layer(&s).unwrap_err().field(), Some("numerics.cells"));
}

#[test]
fn transient_settings_in_range_with_defaults() {
    let s = parse(&base()).unwrap();
    let t = &s.transient;
    assert_eq!(
        (t.rtol, t.atol, t.regularisation_per_s, t.t_end_s),
        (1e-6, 1e-9, 1e-5, 2000.0)
    );
    let transient = |t: Value| edited("/transient", Some(t));
    invalid(&transient(json!({"rtol": 0})), "transient.rtol");
    invalid(&transient(json!({"rtol": 1})), "transient.rtol");
    invalid(&transient(json!({"atol": 0})), "transient.atol");
    invalid(
        &transient(json!({"regularisation_per_s": 0})),
        "transient.regularisation_per_s",
    );
    invalid(&transient(json!({"t_end_s": -1})), "transient.t_end_s");
    let s = parse(&transient(json!({"t_end_s": 10}))).unwrap();
    assert_eq!((s.transient.t_end_s, s.transient.rtol), (10.0, 1e-6));
    assert_eq!(
        (s.transient.steady_tolerance, &s.transient.snapshot_times_s),
        (1e-6, &None)
    );
    invalid(
        &transient(json!({"steady_tolerance": 0})),
        "transient.steady_tolerance",
    );
    let times = |t: Value| transient(json!({"t_end_s": 10, "snapshot_times_s": t}));
    let s = parse(&times(json!([0.1, 1, 10]))).unwrap();
    assert_eq!(s.transient.snapshot_times_s, Some(vec![0.1, 1.0, 10.0]));
    // The explicit times survive the canonical JSON.
    assert_eq!(Scenario::from_json_str(&s.to_json()).unwrap(), s);
    invalid(&times(json!([])), "transient.snapshot_times_s");
    invalid(&times(json!([0, 1])), "transient.snapshot_times_s[0]");
    invalid(&times(json!([1, 0.5])), "transient.snapshot_times_s[1]");
    invalid(&times(json!([1, 11])), "transient.snapshot_times_s[1]");
    let e = parse(&times(json!("1 2"))).unwrap_err();
    assert_eq!(e.field(), Some("transient.snapshot_times_s"), "{e}");
}

#[test]
fn slip_and_output_path() {
    rejects(
        "/velocity/slip_m_per_pa_s",
        json!(-1e-3),
        "velocity.slip_m_per_pa_s",
    );
    assert_eq!(
        layer(&accepts("/velocity/slip_m_per_pa_s", json!(1e-3)))
            .unwrap()
            .slip,
        1e-3
    );
    let s = parse(&edited("/velocity", None)).unwrap();
    assert_eq!(s.velocity.slip_m_per_pa_s, 0.0);
    invalid(&edited("/output", Some(json!({"path": ""}))), "output.path");
    let s = parse(&edited("/output", Some(json!({"path": "out/run.h5"})))).unwrap();
    assert_eq!(
        s.output.path.as_deref(),
        Some(std::path::Path::new("out/run.h5"))
    );
}

#[test]
fn malformed_unknown_missing_and_mistyped() {
    let msg = parse_error(
        &PAPER[..PAPER.len() - 10],
        &field_of(&PAPER[..PAPER.len() - 10]),
    );
    assert!(msg.contains("malformed"), "{msg}");
    match Scenario::from_json_str("{ \"geometry\": ") {
        Err(ScenarioError::Parse { line, column, .. }) => assert!(line >= 1 && column >= 1),
        other => panic!("{other:?}"),
    }
    parse_error(&format!("{PAPER} {{}}"), ".");
    let msg = parse_error(
        &edited("/orientation/alpha", Some(json!(1))).to_string(),
        "orientation.alpha",
    );
    assert!(msg.contains("unknown field `alpha`"), "{msg}");
    parse_error(&edited("/colour", Some(json!("red"))).to_string(), "colour");
    parse_error(
        &edited("/rheology/friction/mu_2", Some(json!(1))).to_string(),
        "rheology.friction",
    );
    parse_error(
        &edited("/rheology/friction/law", Some(json!("linear"))).to_string(),
        "rheology.friction.law",
    );
    // An incline without its slope: named as missing, with the range.
    let msg = invalid(&edited("/geometry/slope_deg", None), "geometry.slope_deg");
    assert!(msg.contains("missing") && msg.contains("(0, 90)"), "{msg}");
    parse_error(
        &edited("/geometry/slope_deg", Some(json!("30"))).to_string(),
        "geometry.slope_deg",
    );
    let e = Scenario::from_path(std::path::Path::new("/nonexistent/scenario.json")).unwrap_err();
    assert!(matches!(e, ScenarioError::Read { .. }));
}

/// The path serde reports for a truncated text (whatever it is, it is named).
fn field_of(text: &str) -> String {
    Scenario::from_json_str(text)
        .unwrap_err()
        .field()
        .expect("parse errors name a field")
        .to_owned()
}

#[test]
fn to_json_is_canonical_and_round_trips() {
    let s = parse(&base()).unwrap();
    let text = s.to_json();
    assert!(
        text.contains("\"cells\": 400") && text.contains("\"t_end_s\": 2000.0"),
        "{text}"
    );
    let again = Scenario::from_json_str(&text).unwrap();
    assert_eq!(again, s);
    assert_eq!(again.to_json(), text);
}

#[test]
fn incline_resolves_si_units() {
    let s = parse(&base()).unwrap();
    let p = layer(&s).unwrap();
    let h = 100.0 * 0.0019;
    assert!((p.height() - h).abs() < 1e-15);
    assert!((p.orientation.alpha - 0.01 * h * h).abs() < 1e-18);
    assert!(
        matches!(p.orientation.bed, WallCondition::Jump { nu, .. } if (nu - 0.05 * h).abs() < 1e-15)
    );
    assert!(matches!(p.geometry, model::Geometry::Incline { gravity, .. } if gravity == 9.81));
    assert_eq!((p.bulk_density, p.slip), (0.1, 0.0));
    assert_eq!(p.orientation.shape.lambda, 0.8);
    let s = accepts("/orientation/nu_bar_s", json!(0));
    let flat = orientation::SymTensor::flat_bed();
    assert_eq!(
        layer(&s).unwrap().orientation.bed,
        WallCondition::Fixed(flat)
    );
    let s = parse(&edited("/gravity_m_s2", None)).unwrap();
    assert_eq!(s.gravity_m_s2, model::STANDARD_GRAVITY);
}

/// The physics section refuses combinations that do not fit together, with
/// the field and the reason.
#[test]
fn inconsistent_physics_is_refused_with_the_reason() {
    let with = |path: &str, value: serde_json::Value| edited(path, Some(value));
    // A wall condition without diffusion.
    let mut v = with(
        "/physics",
        json!({"diffusion": false, "wall_condition": "jump"}),
    );
    let e = parse(&v).unwrap_err();
    assert_eq!(e.field(), Some("physics.wall_condition"));
    assert!(
        e.to_string().contains("needs orientational diffusion"),
        "{e}"
    );
    // Feedback on the stress without the orientation.
    v = with(
        "/physics",
        json!({"orientation": false, "stress": "anisotropic"}),
    );
    v.as_object_mut().unwrap().remove("orientation");
    let e = parse(&v).unwrap_err();
    assert_eq!(e.field(), Some("physics.stress"));
    // Nothing left to solve.
    v = with(
        "/physics",
        json!({"orientation": false, "velocity": {"from": "bagnold"}}),
    );
    v.as_object_mut().unwrap().remove("orientation");
    assert_eq!(parse(&v).unwrap_err().field(), Some("physics.velocity"));
    // The orientation section with the orientation off.
    v = with("/physics", json!({"orientation": false}));
    let e = parse(&v).unwrap_err();
    assert_eq!(e.field(), Some("orientation"));
    // Diffusion off: alpha is not used, so it must not be given.
    v = with("/physics", json!({"diffusion": false}));
    assert_eq!(
        parse(&v).unwrap_err().field(),
        Some("orientation.alpha_bar")
    );
    // A Dirichlet wall takes no nu.
    v = with("/physics", json!({"wall_condition": "dirichlet"}));
    assert_eq!(parse(&v).unwrap_err().field(), Some("orientation.nu_bar_s"));
    // A stress with a prescribed velocity is not computed.
    v = with(
        "/physics",
        json!({"stress": "isotropic", "velocity": {"from": "uniform_shear", "shear_rate_per_s": 1}}),
    );
    assert_eq!(parse(&v).unwrap_err().field(), Some("physics.stress"));
    // A table must cover the layer.
    v = with(
        "/physics",
        json!({"velocity": {"from": "table", "y_m": [0, 0.1], "v_m_s": [0, 1]}}),
    );
    let e = parse(&v).unwrap_err();
    assert_eq!(e.field(), Some("physics.velocity.y_m"));
    assert!(e.to_string().contains("cover the layer"), "{e}");
    // An incline has no top wall; a Couette cell needs one, and no slope.
    v = with(
        "/orientation/top_wall",
        json!({"nu_bar_s": 0.02, "tensor": "flat"}),
    );
    assert_eq!(parse(&v).unwrap_err().field(), Some("orientation.top_wall"));
    v = with("/geometry/kind", json!("couette"));
    assert_eq!(parse(&v).unwrap_err().field(), Some("geometry.slope_deg"));
    // A homogeneous scene has no rheology.
    v = with(
        "/geometry",
        json!({"kind": "homogeneous", "flow": "simple_shear", "rate_per_s": 1}),
    );
    v.as_object_mut().unwrap().remove("orientation");
    assert_eq!(parse(&v).unwrap_err().field(), Some("rheology"));
    // A velocity gradient must be traceless.
    v = with(
        "/geometry",
        json!({"kind": "homogeneous", "velocity_gradient_per_s": [[1, 0, 0], [0, 0, 0], [0, 0, 0]]}),
    );
    for k in ["orientation", "rheology", "velocity"] {
        v.as_object_mut().unwrap().remove(k);
    }
    let e = parse(&v).unwrap_err();
    assert_eq!(e.field(), Some("geometry.velocity_gradient_per_s"));
    assert!(e.to_string().contains("traceless"), "{e}");
    // A rate schedule: only for a homogeneous scene, and a valid table.
    let homogeneous = |schedule: serde_json::Value| {
        let mut v = with(
            "/geometry",
            json!({"kind": "homogeneous", "flow": "simple_shear", "rate_per_s": 1,
                   "rate_scale_schedule": schedule}),
        );
        for k in ["orientation", "rheology", "velocity"] {
            v.as_object_mut().unwrap().remove(k);
        }
        v
    };
    assert!(parse(&homogeneous(
        json!({"times_s": [50, 50], "values": [1, -1]})
    ))
    .is_ok());
    for (schedule, rule) in [
        (json!({"times_s": [2, 1], "values": [1, -1]}), "decrease"),
        (json!({"times_s": [1, 1, 1], "values": [1, 0, -1]}), "three"),
        (json!({"times_s": [1], "values": [1, 2]}), "as many"),
        (json!({"times_s": [-1], "values": [1]}), ">= 0"),
    ] {
        let e = parse(&homogeneous(schedule)).unwrap_err();
        assert_eq!(e.field(), Some("geometry.rate_scale_schedule"), "{e}");
        assert!(e.to_string().contains(rule), "{e}");
    }
    let e = parse(&with(
        "/geometry/rate_scale_schedule",
        json!({"times_s": [1], "values": [1]}),
    ))
    .unwrap_err();
    assert_eq!(e.field(), Some("geometry.rate_scale_schedule"), "{e}");
}

/// No shipped scenario (paper cases, scenes) is outside the model's range.
#[test]
fn every_shipped_scenario_is_inside_the_models_range() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut count = 0;
    for dir in ["", "paper", "paper-dense", "scenes"] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "json") {
                let s = Scenario::from_path(&path)
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                s.validate()
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                count += 1;
            }
        }
    }
    assert_eq!(count, 32);
}

/// A layer's drive over time: an incline's slope table in degrees (in
/// place of `slope_deg`), a Couette wall's scale table; each refused where it
/// does not apply, with a prescribed velocity, or when its table breaks a rule.
#[test]
fn layer_drives_are_checked_field_by_field() {
    let table = |t: Value, v: Value| json!({"times_s": t, "values": v});
    // The slope over time replaces the slope: given alone, it is accepted and
    // the layer starts at the table's first value.
    let mut v = edited("/geometry/slope_deg", None);
    v["geometry"]["slope_deg_schedule"] = table(json!([0, 100, 100]), json!([30, 30, 32]));
    let s = parse(&v).expect("a slope schedule alone");
    let l = layer(&s).unwrap();
    let drive = l.drive.as_ref().expect("the layer has the drive");
    assert_eq!(drive.target, model::DriveTarget::Slope);
    assert_eq!(l.geometry_at(0.0), l.geometry);
    let model::Geometry::Incline { slope, .. } = l.geometry_at(150.0) else {
        panic!("an incline");
    };
    assert!((slope - 32f64.to_radians()).abs() < 1e-15);
    // Both the slope and its table: refused.
    let msg = rejects(
        "/geometry/slope_deg_schedule",
        table(json!([0]), json!([30])),
        "geometry.slope_deg_schedule",
    );
    assert!(msg.contains("slope_deg is also given"), "{msg}");
    // Each value a slope in (0, 90) degrees.
    for bad in [0.0, 90.0, 95.0] {
        let mut v = edited("/geometry/slope_deg", None);
        v["geometry"]["slope_deg_schedule"] = table(json!([0, 1]), json!([30, bad]));
        let msg = invalid(&v, "geometry.slope_deg_schedule.values");
        assert!(msg.contains("must be in (0, 90)"), "{msg}");
    }
    // The table's own rules, named by the field.
    let mut v = edited("/geometry/slope_deg", None);
    v["geometry"]["slope_deg_schedule"] = table(json!([2, 1]), json!([30, 31]));
    assert!(invalid(&v, "geometry.slope_deg_schedule").contains("decrease"));
    // A Couette wall's scale: not on an incline.
    rejects(
        "/geometry/drive_scale_schedule",
        table(json!([1, 1]), json!([1, -1])),
        "geometry.drive_scale_schedule",
    );
    // On a Couette cell: accepted, any sign; a bad table is refused.
    let couette = |schedule: Value| {
        let mut v = base();
        v["geometry"] = json!({"kind": "couette", "gap_diameters": 100,
                               "normal_stress_pa": 100, "top_wall_speed_m_s": 0.5,
                               "drive_scale_schedule": schedule});
        v["orientation"]["top_wall"] = json!({"nu_bar_s": 0.05, "tensor": "flat"});
        v
    };
    let s = parse(&couette(table(json!([20, 20]), json!([1, -1])))).expect("a reversal");
    let l = layer(&s).unwrap();
    assert_eq!(l.geometry_at(19.0).top_speed(), Some(0.5));
    assert_eq!(l.geometry_at(20.0).top_speed(), Some(-0.5));
    assert!(invalid(
        &couette(table(json!([1, 1, 1]), json!([1, 0, -1]))),
        "geometry.drive_scale_schedule"
    )
    .contains("three"));
    // A drive needs the velocity solved.
    let mut v = couette(table(json!([20, 20]), json!([1, -1])));
    v["physics"] = json!({"velocity": {"from": "uniform_shear", "shear_rate_per_s": 2.6}});
    let msg = invalid(&v, "geometry.drive_scale_schedule");
    assert!(msg.contains("velocity solved"), "{msg}");
}

/// A prescribed velocity that means something else in a chute or an
/// annular cell is refused: `uniform_shear` would move a chute's wall at
/// rest and is not a uniform shear of an annulus, and the isotropic profile
/// (`bagnold`) does not shear a chute's plug.
#[test]
fn prescribed_velocities_that_do_not_fit_a_geometry_are_refused() {
    let scene = |name: &str| -> Value {
        let path = format!(
            "{}/../../scenarios/scenes/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    };
    for (name, velocity) in [
        (
            "chute",
            json!({"from": "uniform_shear", "shear_rate_per_s": 0.3}),
        ),
        ("chute", json!({"from": "bagnold"})),
        (
            "annular",
            json!({"from": "uniform_shear", "shear_rate_per_s": 0.3}),
        ),
    ] {
        let mut v = scene(name);
        v["physics"] = json!({ "velocity": velocity });
        let msg = invalid(&v, "physics.velocity.from");
        assert!(msg.contains("give a table"), "{msg}");
    }
}
