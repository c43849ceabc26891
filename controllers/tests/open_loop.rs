//! The open-loop laws: zero torque is exactly 0 whatever the state, gravity compensation is the
//! believed model's gravity torque (checked against the numeric Newton–Euler reference), and both
//! are configured by name with no gains.

use controllers::{Controller, ControllerConfig, JointState, Law, Preset, Reference};
use ur5_dyn_generated::GeneratedRobot;

fn state() -> (JointState, Reference) {
    (
        JointState {
            q: [0.4, -1.2, 0.9, -0.3, 0.8, 0.1],
            qd: [0.5, -0.4, 0.3, 1.0, -2.0, 3.0],
        },
        Reference {
            q: [1.0; 6],
            qd: [2.0; 6],
            qdd: [3.0; 6],
        },
    )
}

#[test]
fn zero_torque_is_zero_and_gravity_compensation_is_the_models_gravity() {
    let (x, r) = state();
    let mut zero = ControllerConfig::preset(Law::ZeroTorque, Preset::Paper)
        .build(GeneratedRobot::Ur5)
        .unwrap();
    assert_eq!(zero.name(), "zero-torque");
    assert_eq!(zero.torque(0.0, &x, &r), [0.0; 6]);
    assert_eq!(*zero.signals(), controllers::ControllerSignals::default());

    let robot = codegen::Robot::from_str_with_extension(
        GeneratedRobot::Ur5.robot_file_text(),
        GeneratedRobot::Ur5.file(),
    )
    .unwrap();
    let reference = codegen::NumericModel::new(&robot).gravity(&x.q);
    for model in [
        Box::new(GeneratedRobot::Ur5) as Box<dyn controllers::Dynamics + Send>,
        Box::new(controllers::PerturbedModel::new(robot.clone())),
        Box::new(GeneratedRobot::Ur5.nominal_base_parameter_set()),
    ] {
        let mut hold = ControllerConfig::preset(Law::GravityCompensation, Preset::Tuned)
            .build(model)
            .unwrap();
        let tau = hold.torque(0.0, &x, &r);
        for i in 0..6 {
            assert!(
                (tau[i] - reference[i]).abs() <= 1e-12 * 60.0,
                "joint {}: {tau:?} vs {reference:?}",
                i + 1
            );
        }
        // the reference and the velocity do not enter
        let still = JointState {
            q: x.q,
            qd: [0.0; 6],
        };
        assert_eq!(hold.torque(1.0, &still, &Reference::default()), tau);
        assert_eq!(hold.signals().tau_equivalent, tau);
        assert_eq!(hold.signals().k1, [0.0; 6]);
    }
}

#[test]
fn open_loop_laws_are_named_and_take_no_gains() {
    for law in Law::OPEN_LOOP {
        assert!(law.is_open_loop());
        assert!(!Law::ALL.contains(&law), "not in the default comparisons");
        assert_eq!(law.name().parse::<Law>().unwrap(), law);
        let text = format!("law = \"{}\"\n", law.name());
        let cfg = ControllerConfig::from_toml_str(&text).unwrap();
        assert_eq!(cfg.law(), law);
        assert!(cfg.validate().is_ok());
        let with_preset = ControllerConfig::from_toml_str(&format!("{text}preset = \"paper\"\n"));
        assert_eq!(with_preset.unwrap(), cfg);
        let err = ControllerConfig::from_toml_str(&format!(
            "{text}kp = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n"
        ))
        .unwrap_err()
        .to_string();
        assert!(err.contains("kp"), "{err}");
        // the configuration round-trips through its TOML
        assert_eq!(
            ControllerConfig::from_toml_str(&cfg.to_toml_string()).unwrap(),
            cfg
        );
    }
    let err = "frobnicate".parse::<Law>().unwrap_err().to_string();
    assert!(
        err.contains("zero-torque") && err.contains("gravity-compensation"),
        "{err}"
    );
}
