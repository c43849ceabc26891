//! Gain configs: presets, TOML (kebab-case, unknown keys rejected, preset overrides) and validation errors.

mod common;

use common::ToyArm;
use controllers::{
    ConfigError, ControllerConfig, FgstsmGains, GainError, JointState, Law, NtsmGains, Preset,
    Reference, SmcGains, Switching,
};

fn gain_error(text: &str) -> GainError {
    match ControllerConfig::from_toml_str(text) {
        Err(ConfigError::Gain(e)) => e,
        other => panic!("expected a gain error, got {other:?}"),
    }
}

#[test]
fn every_preset_validates_builds_and_names_itself() {
    for law in Law::ALL {
        for preset in Preset::ALL {
            let config = ControllerConfig::preset(law, preset);
            config
                .validate()
                .unwrap_or_else(|e| panic!("{law}/{preset}: {e}"));
            assert_eq!(config.law(), law);
            let mut c = config.build(ToyArm).unwrap();
            assert_eq!(c.name(), law.name());
            let tau = c.torque(0.0, &JointState::default(), &Reference::default());
            assert!(tau.iter().all(|t| t.is_finite()));
            let boxed: Box<dyn controllers::Dynamics + Send> = Box::new(ToyArm);
            assert!(config.build(boxed).is_ok());
            assert_eq!(
                ControllerConfig::from_names(law.name(), preset.name()).unwrap(),
                config
            );
        }
    }
    assert!(matches!(
        ControllerConfig::from_names("pid", "paper"),
        Err(ConfigError::UnknownLaw(_))
    ));
    assert!(matches!(
        ControllerConfig::from_names("smc", "best"),
        Err(ConfigError::UnknownPreset(_))
    ));
}

#[test]
fn presets_round_trip_through_toml() {
    for law in Law::ALL {
        for preset in Preset::ALL {
            let config = ControllerConfig::preset(law, preset);
            let text = config.to_toml_string();
            assert!(
                text.contains(&format!("law = \"{}\"", law.name())),
                "{text}"
            );
            assert_eq!(
                ControllerConfig::from_toml_str(&text).unwrap(),
                config,
                "{text}"
            );
        }
    }
}

#[test]
fn full_toml_with_kebab_case_keys() {
    let text = r#"
        law = "fgstsm"
        beta = [0.2, 0.21, 0.55, 0.62, 0.49, 0.32]
        gamma = [1.5, 1.5, 1.5, 1.5, 1.5, 1.5]
        k2 = [10, 9, 13, 3, 32, 43]
        switching = { pow = 0.5 }
        phi = [0.01, 0.01, 0.01, 0.01, 0.01, 0.01]
        regularization = { epsilon = [1e-3, 1e-3, 1e-3, 0, 0, 0] }
        sample-period = 0.002
        k1-min = [5, 4, 4.5, 4.5, 4.5, 4.5]
        k1-max = [19, 16, 18, 18, 18, 18]
        s-dot-time-constant = 0.01
        rules = [
            ["VL", "VL", "L", "ME", "S"],
            ["VL", "L", "ME", "S", "VS"],
            ["ME", "S", "VS", "S", "ME"],
            ["VS", "S", "ME", "L", "VL"],
            ["S", "ME", "L", "VL", "VL"],
        ]
    "#;
    let ControllerConfig::Fgstsm(g) = ControllerConfig::from_toml_str(text).unwrap() else {
        panic!("wrong law")
    };
    assert_eq!(g.switching, Switching::Pow(0.5));
    assert_eq!(g.sample_period, 0.002);
    assert_eq!(g.s_universe, [0.05; 6], "default S");
    assert_eq!(g.s_dot_universe, [0.5; 6], "default D");
    assert_eq!(g.singletons, [0.0, 0.25, 0.5, 0.75, 1.0]);
    assert_eq!(g.rules, FgstsmGains::paper().rules);
}

#[test]
fn preset_with_overrides() {
    let config = ControllerConfig::from_toml_str(
        "law = \"smc\"\npreset = \"paper\"\nswitching = \"sat\"\nk1 = [1, 2, 3, 4, 5, 6]\n",
    )
    .unwrap();
    let expected = SmcGains {
        switching: Switching::Sat,
        k1: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        ..SmcGains::paper()
    };
    assert_eq!(config, ControllerConfig::Smc(expected));

    let config = ControllerConfig::from_toml_str(
        "law = \"ntsm\"\npreset = \"tuned\"\nregularization = \"off\"\n",
    )
    .unwrap();
    let ControllerConfig::Ntsm(g) = config else {
        panic!()
    };
    assert_eq!(
        g,
        NtsmGains {
            regularization: controllers::Regularization::Off,
            ..NtsmGains::tuned()
        }
    );
}

#[test]
fn unknown_missing_and_snake_case_keys_are_rejected() {
    for (text, needle) in [
        (
            "law = \"smc\"\npreset = \"paper\"\nlamda = [3, 3, 3, 3, 3, 3]\n",
            "lamda",
        ),
        (
            "law = \"fgstsm\"\npreset = \"paper\"\nk1_min = [1, 1, 1, 1, 1, 1]\n",
            "k1_min",
        ),
        ("law = \"smc\"\nk1 = [1, 1, 1, 1, 1, 1]\n", "lambda"),
        ("law = \"smc\"\npreset = \"paper\"\nk1 = [1, 1, 1]\n", "k1"),
        (
            "law = \"smc\"\npreset = \"paper\"\nswitching = \"relay\"\n",
            "relay",
        ),
    ] {
        let err = ControllerConfig::from_toml_str(text).unwrap_err();
        assert!(matches!(err, ConfigError::Toml(_)), "{err:?}");
        assert!(
            err.to_string().contains(needle),
            "'{err}' should mention '{needle}'"
        );
    }
    assert!(matches!(
        ControllerConfig::from_toml_str("k1 = 1"),
        Err(ConfigError::MissingLaw)
    ));
    assert!(matches!(
        ControllerConfig::from_toml_str("law = \"lqr\""),
        Err(ConfigError::UnknownLaw(_))
    ));
    assert!(matches!(
        ControllerConfig::from_toml_str("law = \"smc\"\npreset = \"fast\""),
        Err(ConfigError::UnknownPreset(_))
    ));
}

#[test]
fn validation_errors_name_field_and_joint() {
    let e = gain_error("law = \"smc\"\npreset = \"paper\"\nk2 = [7, 6, -8, 5, 3.5, 5]\n");
    assert_eq!(
        e,
        GainError::Negative {
            field: "k2",
            joint: 3,
            value: -8.0
        }
    );
    assert!(e.to_string().contains("`k2` of joint 3"), "{e}");

    for bad in ["1.0", "2.0", "2.5", "0.9"] {
        let e = gain_error(&format!(
            "law = \"ntsm\"\npreset = \"paper\"\ngamma = [1.88, 1.88, 1.75, 1.65, {bad}, 1.4]\n"
        ));
        assert!(
            matches!(e, GainError::GammaOutOfRange { joint: 5, .. }),
            "{e:?}"
        );
    }

    let e = gain_error(
        "law = \"smc\"\npreset = \"paper\"\nswitching = \"sat\"\nphi = [0.05, 0, 0.05, 0.05, 0.05, 0.05]\n",
    );
    assert_eq!(
        e,
        GainError::NotPositive {
            field: "phi",
            joint: 2,
            value: 0.0
        }
    );
    let e = gain_error("law = \"ntsm\"\npreset = \"paper\"\nphi = [1, 1, 1, 1, 1, -1]\n");
    assert!(matches!(
        e,
        GainError::NotPositive {
            field: "phi",
            joint: 6,
            ..
        }
    ));
    // `sgn` has no width, so φ = 0 is accepted there.
    ControllerConfig::from_toml_str(
        "law = \"smc\"\npreset = \"paper\"\nphi = [0, 0, 0, 0, 0, 0]\n",
    )
    .unwrap();

    let e = gain_error("law = \"fgstsm\"\npreset = \"paper\"\nk1-min = [4, 4, 4, 20, 4, 4]\n");
    assert_eq!(
        e,
        GainError::K1RangeInverted {
            joint: 4,
            k1_min: 20.0,
            k1_max: 18.0
        }
    );
    assert!(e.to_string().contains("k1-min"), "{e}");

    let e =
        gain_error("law = \"ntsm\"\npreset = \"tuned\"\nbeta = [0.2, nan, 0.5, 0.6, 0.4, 0.3]\n");
    assert!(
        matches!(
            e,
            GainError::NotFinite {
                field: "beta",
                joint: 2,
                ..
            }
        ),
        "{e:?}"
    );
    let e = gain_error(
        "law = \"computed-torque\"\nkp = [1, 1, 1, 1, 1, inf]\nkd = [1, 1, 1, 1, 1, 1]\n",
    );
    assert!(
        matches!(
            e,
            GainError::NotFinite {
                field: "kp",
                joint: 6,
                ..
            }
        ),
        "{e:?}"
    );

    let e = gain_error("law = \"ntsm\"\npreset = \"paper\"\nswitching = { pow = 1.5 }\n");
    assert!(
        matches!(
            e,
            GainError::OutOfRange {
                field: "switching.pow",
                ..
            }
        ),
        "{e:?}"
    );
    let e = gain_error("law = \"ntsm\"\npreset = \"paper\"\nsample-period = 0\n");
    assert!(
        matches!(
            e,
            GainError::OutOfRange {
                field: "sample-period",
                ..
            }
        ),
        "{e:?}"
    );
    let e = gain_error("law = \"fgstsm\"\npreset = \"paper\"\ns-dot-time-constant = -1\n");
    assert!(
        matches!(
            e,
            GainError::OutOfRange {
                field: "s-dot-time-constant",
                ..
            }
        ),
        "{e:?}"
    );
    let e = gain_error(
        "law = \"fgstsm\"\npreset = \"paper\"\ns-universe = [0.05, 0.05, 0, 0.05, 0.05, 0.05]\n",
    );
    assert!(
        matches!(
            e,
            GainError::NotPositive {
                field: "s-universe",
                joint: 3,
                ..
            }
        ),
        "{e:?}"
    );
    let e = gain_error(
        "law = \"fgstsm\"\npreset = \"paper\"\nsingletons = [0, 0.25, 0.5, 0.75, 1.2]\n",
    );
    assert!(
        matches!(
            e,
            GainError::OutOfRange {
                field: "singletons",
                ..
            }
        ),
        "{e:?}"
    );
    let e = gain_error(
        "law = \"ntsm\"\npreset = \"paper\"\nregularization = { epsilon = [0, 0, -1, 0, 0, 0] }\n",
    );
    assert!(
        matches!(
            e,
            GainError::Negative {
                field: "regularization.epsilon",
                joint: 3,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn constructors_validate_too() {
    let gains = SmcGains {
        lambda: [3.0, 3.0, 0.0, 3.0, 3.0, 3.0],
        ..SmcGains::paper()
    };
    assert!(matches!(
        controllers::Smc::new(ToyArm, gains),
        Err(GainError::NotPositive {
            field: "lambda",
            joint: 3,
            ..
        })
    ));
    let gains = NtsmGains {
        gamma: [1.88, 2.0, 1.75, 1.65, 1.48, 1.4],
        ..NtsmGains::paper()
    };
    assert!(matches!(
        controllers::Ntsm::new(ToyArm, gains),
        Err(GainError::GammaOutOfRange { joint: 2, .. })
    ));
}

#[test]
fn sample_period_and_paths() {
    let mut config = ControllerConfig::preset(Law::Fgstsm, Preset::Tuned);
    assert_eq!(config.sample_period(), Some(1e-3));
    config.set_sample_period(2e-3);
    assert_eq!(config.sample_period(), Some(2e-3));
    let mut smc = ControllerConfig::preset(Law::Smc, Preset::Tuned);
    smc.set_sample_period(2e-3);
    assert_eq!(smc.sample_period(), None);

    let ControllerConfig::Fgstsm(g) = &mut config else {
        panic!()
    };
    g.fis_file = Some("k1.fis".into());
    config.resolve_paths(std::path::Path::new("/etc/scenarios"));
    let ControllerConfig::Fgstsm(g) = &config else {
        panic!()
    };
    assert_eq!(
        g.fis_file.as_deref(),
        Some(std::path::Path::new("/etc/scenarios/k1.fis"))
    );
    // A missing file is reported with its path when building.
    let err = config.build(ToyArm).err().expect("missing file must fail");
    assert!(
        matches!(err, ConfigError::Io { .. }) && err.to_string().contains("/etc/scenarios/k1.fis"),
        "{err}"
    );
}

#[test]
fn fgstsm_from_a_fis_file_matches_the_table() {
    let (with_file, path) = common::fgstsm_with_table_fis("test");
    let mut a = with_file.build(ToyArm).unwrap();
    let mut b = ControllerConfig::preset(Law::Fgstsm, Preset::Tuned)
        .build(ToyArm)
        .unwrap();
    std::fs::remove_file(&path).unwrap();
    let mut rng = common::Rng::new(7);
    for k in 0..50 {
        let state = JointState {
            q: rng.vector(-0.1, 0.1),
            qd: rng.vector(-0.5, 0.5),
        };
        let reference = Reference {
            q: [0.0; 6],
            qd: [0.0; 6],
            qdd: rng.vector(-1.0, 1.0),
        };
        let (ta, tb) = (
            a.torque(k as f64 * 1e-3, &state, &reference),
            b.torque(k as f64 * 1e-3, &state, &reference),
        );
        for i in 0..6 {
            assert!((ta[i] - tb[i]).abs() <= 1e-9 * (1.0 + tb[i].abs()));
            assert!((a.signals().k1[i] - b.signals().k1[i]).abs() < 1e-9);
        }
    }
}

#[test]
fn embeds_in_a_scenario_file_with_presets() {
    #[derive(serde::Deserialize)]
    #[allow(dead_code)]
    struct Scenario {
        name: String,
        controller: ControllerConfig,
    }
    let scenario: Scenario = toml::from_str(
        "name = \"N1\"\n[controller]\nlaw = \"ntsm\"\npreset = \"tuned\"\nsample-period = 0.002\n",
    )
    .unwrap();
    assert_eq!(
        scenario.controller,
        ControllerConfig::Ntsm(NtsmGains {
            sample_period: 0.002,
            ..NtsmGains::tuned()
        })
    );
    let err = toml::from_str::<Scenario>(
        "name = \"x\"\n[controller]\nlaw = \"smc\"\npreset = \"paper\"\nk1 = [1, 1, 1, -1, 1, 1]\n",
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("`k1` of joint 4"), "{err}");
}
