//! Scenario fields for URDF arms are validated and named.

use usde_sim::Scenario;

const PANDA: &str = include_str!("../../../scenarios/gravity-panda.toml");
const SCARA: &str = include_str!("../../../scenarios/paper-sim.toml");

fn load(text: &str) -> Result<Scenario, String> {
    let source = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/x.toml");
    Scenario::from_toml(source, text).map_err(|e| e.to_string())
}

#[test]
fn urdf_scenario_fields_are_checked() {
    assert_eq!(load(PANDA).unwrap().joints(), 7);
    let e = load(&PANDA.replace(
        "urdf = \"../models/panda-like.urdf\"",
        "urdf = \"../models/nope.urdf\"",
    ))
    .unwrap_err();
    assert!(e.contains("`plant.urdf`") && e.contains("nope.urdf"), "{e}");
    assert!(
        e.contains("a relative path is taken from the scenario file's folder")
            && e.contains("scenarios"),
        "{e}"
    );
    let e = load(&PANDA.replace("urdf = \"../models/panda-like.urdf\"\n", "")).unwrap_err();
    assert!(e.contains("`plant.urdf`: is required"), "{e}");
    let e =
        load(&PANDA.replace("gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, -9.81]")).unwrap_err();
    assert!(
        e.contains("`plant.gravity`: must be 3 finite numbers [m/s^2], got [0.0, -9.81]"),
        "{e}"
    );
    let e = load(&PANDA.replace("K = [", "K = [1.0, ")).unwrap_err();
    assert!(e.contains("`gains.K`: needs 7 entries"), "{e}");
    let e = load(&format!("{PANDA}\n[controller_model]\nm3 = 2.0\n")).unwrap_err();
    assert!(
        e.contains("`controller_model`") && e.contains("scara"),
        "{e}"
    );
    let e = load(&format!(
        "{PANDA}\n[controller_model]\nlast_mass_scale = -1.0\n"
    ))
    .unwrap_err();
    assert!(
        e.contains("`controller_model.last_mass_scale`: must be positive"),
        "{e}"
    );
    let e = load(&format!(
        "{SCARA}\n[controller_model]\nlast_mass_scale = 1.2\n"
    ))
    .unwrap_err();
    assert!(
        e.contains("`controller_model.last_mass_scale`") && e.contains("m4"),
        "{e}"
    );
    let e = load(&SCARA.replace(
        "model = \"scara\"",
        "model = \"scara\"\nurdf = \"../models/scara.urdf\"",
    ))
    .unwrap_err();
    assert!(e.contains("`plant.urdf`: only applies"), "{e}");
}

const EXP_SINE: &str = include_str!("../../../scenarios/paper-exp-sine.toml");

#[test]
fn a_controller_listed_twice_is_refused() {
    let e = load(&EXP_SINE.replace(
        "controllers = [\"pd\", \"ndo\", \"usde\", \"mude\", \"gmo\"]",
        "controllers = [\"usde\", \"pd\", \"usde\"]",
    ))
    .unwrap_err();
    assert!(e.contains("`controllers`: `usde` is listed twice"), "{e}");
}

#[test]
fn every_metric_window_holds_samples() {
    for d in ["0.5", "1.0"] {
        let e = load(&EXP_SINE.replace("duration = 10.0", &format!("duration = {d}"))).unwrap_err();
        assert!(e.contains("`duration`") && e.contains("[1 s, end]"), "{e}");
    }
    assert!(load(&EXP_SINE.replace("duration = 10.0", "duration = 1.01")).is_ok());
    let e =
        load(&EXP_SINE.replace("substeps = 10", "substeps = 10\noutput_every = 6.0")).unwrap_err();
    assert!(
        e.contains("`execution.output_every`") && e.contains("second half"),
        "{e}"
    );
}

#[test]
fn runs_beyond_the_budget_are_refused_before_they_start() {
    use usde_sim::Budget;
    let budget = Budget::default();
    let s = load(EXP_SINE).unwrap();
    assert_eq!(s.work().steps, 80_000.0);
    assert!(s.check_budget(&budget).is_ok());
    let cases = [
        ("duration = 10.0", "duration = 1e12", "`duration`"),
        (
            "substeps = 10",
            "substeps = 1000000000000",
            "`execution.substeps`",
        ),
        ("period = 1.25e-3", "period = 1e-12", "`execution.substeps`"),
    ];
    for (from, to, field) in cases {
        let s = load(&EXP_SINE.replace(from, to)).unwrap();
        let e = s.check_budget(&budget).unwrap_err().to_string();
        assert!(e.contains(field) && e.contains("--max-steps"), "{to}: {e}");
        assert!(!e.contains('\n'));
    }
    let continuous = load(&SCARA.replace("step = 1e-4", "step = 1e-12")).unwrap();
    let e = continuous.check_budget(&budget).unwrap_err().to_string();
    assert!(e.contains("`execution.step`"), "{e}");
    // Recording every tick of a long run: too many samples, though the steps fit a raised budget.
    let s = load(&EXP_SINE.replace("duration = 10.0", "duration = 40000.0")).unwrap();
    let raised = Budget {
        steps: 1e12,
        ..budget
    };
    let e = s.check_budget(&raised).unwrap_err().to_string();
    assert!(
        e.contains("`execution.output_every`") && e.contains("--max-samples"),
        "{e}"
    );
}

#[test]
fn a_wrong_value_in_execution_names_its_field() {
    let e = load(&EXP_SINE.replace("substeps = 10", "substeps = \"ten\"")).unwrap_err();
    assert!(e.contains("`execution.substeps`: invalid type"), "{e}");
    let e = load(&EXP_SINE.replace("substeps = 10", "substeps = 10\nstep = 1e-4")).unwrap_err();
    assert!(e.contains("`execution.step` only applies"), "{e}");
    let e = load(&EXP_SINE.replace("substeps = 10\n", "")).unwrap_err();
    assert!(e.contains("`execution.substeps` is required"), "{e}");
    let e = load(&SCARA.replace("step = 1e-4", "step = 1e-4\nperiod = 1e-3")).unwrap_err();
    assert!(e.contains("`execution.period` only applies"), "{e}");
}

#[test]
fn what_a_run_builds_is_refused_at_load_not_at_run() {
    // 1e-50 is a positive k in f64 but 0 in f32: the f32 USDE cannot be built. Loading builds
    // every listed controller in the chosen scalar, so the scenario is refused there, naming
    // the field, and `run` can only fail by diverging.
    let f32_text = EXP_SINE.replace("substeps = 10", "substeps = 10\nscalar = \"f32\"");
    assert!(load(&f32_text).is_ok());
    let e = load(&f32_text.replace("k = 0.3", "k = 1e-50")).unwrap_err();
    assert!(e.contains("`gains.k`") && e.contains("positive"), "{e}");
    assert!(
        load(&EXP_SINE.replace("k = 0.3", "k = 1e-50")).is_ok(),
        "fine in f64"
    );
    // Every kind is built, not only the listed ones, since `run` takes any kind: a scenario
    // listing only the NDO is refused too, and one listing only PD runs the USDE.
    let only = |list: &str, text: &str| {
        text.replace(
            "controllers = [\"pd\", \"ndo\", \"usde\", \"mude\", \"gmo\"]",
            &format!("controllers = [{list}]"),
        )
    };
    assert!(load(&only("\"ndo\"", &f32_text.replace("k = 0.3", "k = 1e-50"))).is_err());
    let short = EXP_SINE.replace("duration = 10.0", "duration = 2.0");
    let pd = load(&only("\"pd\"", &short)).unwrap();
    assert_eq!(pd.controllers(), [usde_sim::Kind::Pd]);
    assert!(pd.run(usde_sim::Kind::Usde, &|_| {}).is_ok());
}
