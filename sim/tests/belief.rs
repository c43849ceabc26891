//! `[model]`: the controllers' belief as a varied robot file, run on the same generated code as
//! the plant at its own base parameters. A computed-torque controller that knows the plant's
//! payload tracks it as well as the nominal one tracks the nominal arm (only the zero-order
//! hold's lag remains), while the one that does not is ten times worse or more; a belief with a payload the plant lacks is as wrong the other way; bad
//! `[model]` values are named errors under `model.`.

use sim::config::Scenario;
use sim::simulate::{NoSink, Simulation};

const PAYLOAD: &str = "[payload]\nmass = 2.0\ncom = [0.0, 0.0, 0.05]\n";

fn worst_error(text: &str) -> f64 {
    let sc = Scenario::from_toml_str(text, "belief.toml", "belief", None)
        .unwrap_or_else(|e| panic!("{e}"));
    let sim = Simulation::new(&sc).expect("sets up");
    let r = sim
        .run(&sc.controller, &mut NoSink, &mut |_| {})
        .expect("runs");
    assert!(r.stop.is_none(), "ran to the end");
    r.metrics
        .max_error
        .expect("computed")
        .iter()
        .fold(0.0f64, |m, e| m.max(e.abs()))
}

fn scenario(plant: bool, model: bool) -> String {
    let mut text = String::from(
        "duration = 3.0\n[controller]\nlaw = \"computed-torque\"\npreset = \"paper\"\n",
    );
    if plant {
        text.push_str(&PAYLOAD.replace("[payload]", "[plant.payload]"));
    }
    if model {
        text.push_str(&PAYLOAD.replace("[payload]", "[model.payload]"));
    }
    text
}

#[test]
fn a_controller_that_knows_the_payload_tracks_as_if_there_were_none() {
    let exact = worst_error(&scenario(false, false));
    let informed = worst_error(&scenario(true, true));
    let unaware = worst_error(&scenario(true, false));
    let imagined = worst_error(&scenario(false, true));
    eprintln!("exact {exact:e}, informed {informed:e}, unaware {unaware:e}, imagined {imagined:e}");
    // exact model, zero initial error: what remains is the zero-order hold's lag
    assert!(
        informed < 1.5 * exact,
        "payload model on payload plant {informed:e} rad vs nominal on nominal {exact:e}"
    );
    assert!(unaware > 10.0 * informed, "unaware: {unaware:e} rad");
    assert!(
        imagined > 10.0 * exact,
        "imagined payload: {imagined:e} rad"
    );
}

#[test]
fn bad_model_values_are_named_under_model() {
    for (text, key) in [
        (
            "[model.payload]\nmass = -1.0\ncom = [0.0, 0.0, 0.0]\n",
            "model.payload.mass",
        ),
        (
            "[model.mismatch]\nmass-scale = [1.0, 1.0, 0.0, 1.0, 1.0, 1.0]\n",
            "model.mismatch.mass-scale",
        ),
        (
            "[model]\narmature = [0.1, 0.1, 0.1, 0.1, 0.1, -0.1]\n",
            "model.armature",
        ),
        ("[model]\nfriction = 1\n", "friction"),
    ] {
        let err = Scenario::from_toml_str(text, "belief.toml", "belief", None)
            .err()
            .unwrap_or_else(|| panic!("{text} must be refused"))
            .to_string();
        assert!(
            err.contains("belief.toml") && err.contains(key),
            "{key}: {err}"
        );
    }
}
