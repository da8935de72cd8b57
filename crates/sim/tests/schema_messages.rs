//! No serde jargon reaches a user: in every table of the shipped scenarios a misspelled key is
//! named with the keys there are, every enumerated value names the values there are, and the
//! line reported is the key's own.

use usde_sim::Scenario;

fn load(name: &str, text: &str) -> Result<Scenario, String> {
    let source = format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"));
    Scenario::from_toml(&source, text).map_err(|e| e.to_string())
}

fn shipped() -> Vec<(String, String)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    let mut all: Vec<(String, String)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .collect();
    all.sort();
    all
}

/// A misspelled key in each table (and at the top level) of every shipped scenario.
#[test]
fn a_misspelled_key_in_any_table_is_named_with_the_expected_keys_and_its_line() {
    let mut tables = std::collections::BTreeSet::new();
    for (name, text) in shipped() {
        assert!(load(&name, &text).is_ok(), "{name} loads");
        let lines: Vec<&str> = text.lines().collect();
        // The top level: before the first table.
        let first_table = lines.iter().position(|l| l.starts_with('[')).unwrap();
        let mut targets = vec![(String::new(), first_table)];
        for (i, l) in lines.iter().enumerate() {
            if l.starts_with('[') {
                let table = l.trim_matches(|c| c == '[' || c == ']').to_string();
                targets.push((table, i + 1));
            }
        }
        for (table, at) in targets {
            let mut edited: Vec<&str> = lines.clone();
            edited.insert(at, "zetta = 1.0");
            let e = load(&name, &edited.join("\n")).unwrap_err();
            let field = if table.is_empty() {
                "zetta".to_string()
            } else {
                format!("{table}.zetta")
            };
            let field = field.replace("plant.disturbance", "plant.disturbance[0]");
            assert!(e.contains(&format!("`{field}`")), "{name} [{table}]: {e}");
            assert!(
                e.contains("unknown field `zetta`, expected"),
                "{name} [{table}]: {e}"
            );
            assert!(
                e.contains(&format!("(line {})", at + 1)),
                "{name} [{table}] line {}: {e}",
                at + 1
            );
            assert!(!e.contains("variant of untagged"), "{e}");
            tables.insert(table);
        }
    }
    for t in [
        "",
        "plant",
        "plant.friction",
        "plant.disturbance",
        "controller_model",
        "reference",
        "gains",
        "execution",
        "sensor",
    ] {
        assert!(tables.contains(t), "no shipped scenario has [{t}]");
    }
}

/// Every enumerated value, set wrong, names the field, the expected values and the line.
#[test]
fn a_bad_value_of_every_enumeration_is_named_with_the_expected_ones() {
    let sim = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper-exp-sine.toml"
    ))
    .unwrap();
    let physical = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper-sim-physical-friction.toml"
    ))
    .unwrap();
    let cases: [(&str, &str, &str, &str, &str); 9] = [
        (
            &sim,
            "controllers = [",
            "controllers = [\"lqr\", ",
            "controllers[0]",
            "`pd`, `ndo`, `usde`, `mude`, `gmo`",
        ),
        (
            &sim,
            "model = \"scara\"",
            "model = \"delta\"",
            "plant.model",
            "`scara` or `urdf`",
        ),
        (
            &physical,
            "sign = \"physical\"",
            "sign = \"sideways\"",
            "plant.friction.sign",
            "`paper` or `physical`",
        ),
        (
            &sim,
            "[reference]\nkind = \"sine\"",
            "[reference]\nkind = \"square\"",
            "reference.kind",
            "`sine` or `step`",
        ),
        (
            &sim,
            "mode = \"sampled\"",
            "mode = \"realtime\"",
            "execution.mode",
            "`continuous` or `sampled`",
        ),
        (
            &sim,
            "[gains]\n",
            "[gains]\nndo_scheme = \"rk4\"\n",
            "gains.ndo_scheme",
            "`exponential` or `forward-euler`",
        ),
        (
            &sim,
            "[execution]\n",
            "[execution]\nscalar = \"f16\"\n",
            "execution.scalar",
            "`f64` or `f32`",
        ),
        (
            &sim,
            "velocity = \"backward-difference\"",
            "velocity = \"kalman\"",
            "sensor.velocity",
            "`exact` or `backward-difference`",
        ),
        (
            &sim,
            "[execution]\n",
            "[execution]\ntorque_feedback = \"measured\"\n",
            "execution.torque_feedback",
            "`applied` or `commanded`",
        ),
    ];
    for (text, from, to, field, expected) in cases {
        assert!(text.contains(from), "{from}");
        let edited = text.replacen(from, to, 1);
        let line = edited[..edited.find(to).unwrap()].matches('\n').count()
            + 1
            + to.matches('\n')
                .count()
                .saturating_sub(if to.ends_with('\n') { 1 } else { 0 });
        let e = load("x.toml", &edited).unwrap_err();
        assert!(e.contains(&format!("`{field}`")), "{field}: {e}");
        assert!(e.contains(expected), "{field}: {e}");
        assert!(
            e.contains(&format!("(line {line})")),
            "{field} line {line}: {e}"
        );
    }
    // A value of the wrong type in the two "string or list/table" fields names what is expected.
    let e = load(
        "x.toml",
        &sim.replacen("[plant.friction]\n", "[plant.friction]\nell = 0.1\n", 1),
    )
    .unwrap_err();
    assert!(!e.contains("untagged"), "{e}");
    let e = load(
        "x.toml",
        &sim.replacen("[execution]\n", "[execution]\ntorque_limits = 3.0\n", 1),
    )
    .unwrap_err();
    assert!(
        e.contains("`execution.torque_limits`") && e.contains("\"urdf\" or a list"),
        "{e}"
    );
}

/// A value set from the command line (`usde sweep --set`, `usde tune --param`) is set in the
/// user's text in place, so that an error names the user's own line (it named a line of a
/// re-written file, in an unrelated table).
#[test]
fn an_error_in_a_set_value_names_the_users_line() {
    use usde_sim::sweep;
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper-exp-sine.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let line = text
        .lines()
        .position(|l| l.starts_with("substeps"))
        .unwrap()
        + 1;
    let axes = [sweep::parse_axis("execution.substeps=2.5").unwrap()];
    let point = &sweep::grid(&axes, None)[0];
    let read = |p: &str| std::fs::read_to_string(p).map_err(|e| e.to_string());
    let e = sweep::scenario_at(path, &text, &read, &axes, point)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`execution.substeps`"), "{e}");
    assert!(e.contains(&format!("(line {line})")), "line {line}: {e}");
}
