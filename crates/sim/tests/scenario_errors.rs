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
    let e = load(&PANDA.replace("urdf = \"../models/panda-like.urdf\"\n", "")).unwrap_err();
    assert!(e.contains("`plant.urdf`: is required"), "{e}");
    let e =
        load(&PANDA.replace("gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, -9.81]")).unwrap_err();
    assert!(e.contains("`plant.gravity`: needs 3 entries"), "{e}");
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
