//! `sim identify` on data the simulator generates from a known perturbed plant (the UR5 with
//! the `payload` scenario's unmodelled 2 kg), with sensor noise added: every base parameter is
//! recovered within 4 of its stated standard deviations, the identified model predicts the
//! held-out torque to below the torque noise level while the robot file's β is off by the
//! payload, and malformed recordings fail with exit 2 and a message naming file, line and value.

use std::path::{Path, PathBuf};
use std::process::Command;

use sim::config::{GeneratedRobot, RobotName, Scenario};
use sim::identify::data::Recording;

const SIGMA_Q: f64 = 2e-6; // rad, encoder noise
const SIGMA_TAU: f64 = 0.05; // N·m, torque noise

fn sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sim"))
}

fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Standard normal draws (SplitMix64 + Box–Muller), reproducible.
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn next(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// Runs the `payload` scenario under computed torque and writes its q and τ with noise added
/// (positions only: the velocities must come from the differentiation).
fn noisy_recording(out: &Path) -> PathBuf {
    let run = out.join("run");
    let status = sim()
        .args([
            "run",
            "payload",
            "--law",
            "computed-torque",
            "--no-plots",
            "--force",
            "-o",
        ])
        .arg(&run)
        .status()
        .expect("sim runs");
    assert!(status.success());
    let clean = Recording::read(&run.join("timeseries.csv")).expect("the simulator's CSV reads");
    let mut rng = Normal(7);
    let mut text = String::from("t");
    for i in 1..=6 {
        text.push_str(&format!(",q{i}"));
    }
    for i in 1..=6 {
        text.push_str(&format!(",tau{i}"));
    }
    text.push('\n');
    for k in 0..clean.len() {
        text.push_str(&format!("{}", clean.t0 + k as f64 * clean.dt));
        for i in 0..6 {
            text.push_str(&format!(",{}", clean.q[k][i] + SIGMA_Q * rng.next()));
        }
        for i in 0..6 {
            text.push_str(&format!(",{}", clean.tau[k][i] + SIGMA_TAU * rng.next()));
        }
        text.push('\n');
    }
    let path = out.join("noisy.csv");
    std::fs::write(&path, text).expect("write noisy data");
    path
}

#[test]
fn identification_recovers_the_perturbed_plant_within_its_confidence() {
    let out = dir("identify-payload");
    let data = noisy_recording(&out);
    let result = out.join("id");
    let o = sim()
        .args([
            "identify",
            "--robot",
            "ur5",
            "--held-torque",
            "--physical",
            "--window",
            "0.03",
            "-o",
        ])
        .arg(&result)
        .arg(&data)
        .output()
        .expect("sim identify runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(result.join("identification.json")).expect("json written"),
    )
    .expect("valid json");
    // the true β: the robot file plus the scenario's payload, through the generated grouping
    let scenario = Scenario::load_for("payload", None).expect("built-in");
    let plant = RobotName::Generated(GeneratedRobot::Ur5)
        .varied_robot(None, scenario.payload.as_ref(), None)
        .expect("valid")
        .expect("varied");
    let pi = codegen::regressor::standard_parameters(&codegen::Model::new(&plant));
    let truth = GeneratedRobot::Ur5
        .base_parameters(&pi)
        .expect("P parameters");
    let truth = truth.values();
    let params = json["base_parameters"].as_array().expect("array");
    assert_eq!(params.len(), truth.len());
    let mut worst = 0.0f64;
    for (b, p) in params.iter().enumerate() {
        let (estimate, std) = (p["estimate"].as_f64().unwrap(), p["std"].as_f64().unwrap());
        assert!(std > 0.0 && std.is_finite(), "β{}: std {std}", b + 1);
        worst = worst.max((estimate - truth[b]).abs() / std);
    }
    assert!(worst < 4.0, "worst |β̂ − β|/σ = {worst}");
    // the best-excited parameters are known to better than 0.1 %
    let rel: Vec<f64> = params
        .iter()
        .map(|p| p["relative_std_percent"].as_f64().unwrap_or(f64::INFINITY))
        .collect();
    assert!(rel.iter().any(|&r| r < 0.1), "some β within 0.1 %: {rel:?}");
    let v = &json["validation"];
    for (i, rms) in v["joint_rms_Nm"].as_array().unwrap().iter().enumerate() {
        let rms = rms.as_f64().unwrap();
        assert!(rms < SIGMA_TAU, "joint {}: validation RMS {rms} N·m", i + 1);
    }
    let (identified, nominal) = (
        v["relative_error"].as_f64().unwrap(),
        v["nominal_relative_error"].as_f64().unwrap(),
    );
    assert!(
        identified < 0.02 && nominal > 10.0 * identified,
        "validation: identified {identified}, robot file {nominal}"
    );
    // the consistent set is physical and fits β̂ at least as well as the (physical) truth does
    let physical = &json["physical"];
    for e in physical["pseudo_inertia_min_eigenvalue"]
        .as_array()
        .unwrap()
    {
        assert!(
            e.as_f64().unwrap() > -1e-12,
            "pseudo-inertia eigenvalue {e}"
        );
    }
    let truth_residual = params
        .iter()
        .enumerate()
        .map(|(b, p)| {
            ((p["estimate"].as_f64().unwrap() - truth[b]) / p["std"].as_f64().unwrap()).powi(2)
        })
        .sum::<f64>()
        .sqrt();
    let residual = physical["weighted_residual"].as_f64().unwrap();
    assert!(
        residual <= 1.01 * truth_residual + 0.01,
        "consistent set {residual} vs the truth's {truth_residual}"
    );
    for f in ["parameters.csv", "report.md"] {
        assert!(result.join(f).is_file(), "{f}");
    }
}

#[test]
fn malformed_recordings_are_named_errors_with_exit_2() {
    let out = dir("identify-errors");
    let header = "t,q1,q2,q3,q4,q5,q6,tau1,tau2,tau3,tau4,tau5,tau6\n";
    let row = |t: f64| format!("{t},0,0,0,0,0,0,1,1,1,1,1,1\n");
    let cases = [
        (
            "no-tau",
            "t,q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0,0\n".to_string(),
            vec!["line 1", "tau_i_Nm"],
        ),
        (
            "nan",
            format!("{header}{}0.001,0,NaN,0,0,0,0,1,1,1,1,1,1\n", row(0.0)),
            vec!["line 3", "`q2`", "NaN"],
        ),
        (
            "text",
            format!("{header}{}0.001,0,0,0,0,0,0,1,x1,1,1,1,1\n", row(0.0)),
            vec!["line 3", "`tau2`", "\"x1\""],
        ),
        (
            "backwards",
            format!("{header}{}{}", row(0.0), row(-0.001)),
            vec!["line 3", "does not increase"],
        ),
        (
            "uneven",
            format!("{header}{}{}{}", row(0.0), row(0.001), row(0.005)),
            vec!["line 4", "uniformly sampled"],
        ),
        (
            "short",
            format!(
                "{header}{}",
                (0..40).map(|k| row(k as f64 * 1e-3)).collect::<String>()
            ),
            vec!["equations", "base parameters"],
        ),
    ];
    for (name, text, needles) in cases {
        let path = out.join(format!("{name}.csv"));
        std::fs::write(&path, text).expect("write case");
        let o = sim()
            .args(["identify", "-o"])
            .arg(out.join(format!("{name}-out")))
            .arg(&path)
            .output()
            .expect("sim runs");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        assert!(
            stderr.contains(&format!("{name}.csv")),
            "{name}: names the file: {stderr}"
        );
        for n in needles {
            assert!(stderr.contains(n), "{name}: expected {n:?} in {stderr}");
        }
    }
}

#[test]
fn an_unphysical_estimate_is_projected_onto_physical_parameters() {
    use sim::identify::consistent::{consistent_parameters, grouping_matrix};
    let robot = RobotName::Generated(GeneratedRobot::Ur5)
        .robot()
        .expect("compiled in");
    let model = codegen::Model::new(&robot);
    let base = codegen::base_parameters::BaseParameters::find(&model, 60, 1).expect("finite");
    let pi0 = codegen::regressor::standard_parameters(&model);
    let k = grouping_matrix(&base);
    let mut beta: Vec<f64> = (&k * nalgebra::DVector::from_column_slice(&pi0))
        .iter()
        .copied()
        .collect();
    // β2 starts from m2: a large negative value has no mass distribution behind it
    let b = base
        .independent
        .iter()
        .position(|&i| i == 10)
        .expect("m2 is a base parameter");
    beta[b] = -5.0;
    let std = vec![1e-3; beta.len()];
    let set = consistent_parameters(&k, &beta, &std, &pi0);
    for e in set.min_eigenvalue {
        assert!(e > -1e-12, "eigenvalue {e}");
    }
    assert!(
        set.pi.iter().step_by(10).all(|&m| m >= -1e-12),
        "masses {:?}",
        set.pi
    );
    assert!(
        set.worst_deviation > 10.0,
        "cannot match a negative mass: {}",
        set.worst_deviation
    );
    // and a physical estimate (the file's own β) is matched to well within its σ
    let exact: Vec<f64> = (&k * nalgebra::DVector::from_column_slice(&pi0))
        .iter()
        .copied()
        .collect();
    let set = consistent_parameters(&k, &exact, &std, &pi0);
    assert!(set.worst_deviation < 0.01, "{}", set.worst_deviation);
}

/// A recording of the robot file's own model along a multi-sine in every joint, τ exact.
fn exact_multisine(seconds: f64) -> Recording {
    let robot = GeneratedRobot::Ur5;
    let b = robot.base_parameter_count();
    let beta = robot.nominal_base_parameters();
    let dt = 1e-3;
    let n = (seconds / dt) as usize;
    let mut rows = vec![0.0; 6 * b];
    let mut q = Vec::new();
    let mut tau = Vec::new();
    for k in 0..n {
        let t = k as f64 * dt;
        let mut qk = [0.0; 6];
        let mut qd = [0.0; 6];
        let mut qdd = [0.0; 6];
        for j in 0..6 {
            for (h, (amp, w)) in [(0.6, 0.9), (0.3, 2.3), (0.15, 4.1)]
                .into_iter()
                .enumerate()
            {
                let w = w * (1.0 + 0.17 * j as f64);
                let phase = 0.7 * (j + h) as f64;
                qk[j] += amp * (w * t + phase).sin();
                qd[j] += amp * w * (w * t + phase).cos();
                qdd[j] -= amp * w * w * (w * t + phase).sin();
            }
        }
        robot
            .base_regressor_into(&qk, &qd, &qdd, &mut rows)
            .expect("rows hold 6·B entries");
        tau.push(std::array::from_fn(|i| {
            (0..b).map(|c| rows[i * b + c] * beta[c]).sum()
        }));
        q.push(qk);
    }
    Recording {
        origin: "multisine".into(),
        dt,
        t0: 0.0,
        q,
        qd: None,
        tau,
        lines: (2..n + 2).collect(),
    }
}

#[test]
fn exact_data_without_validation_and_an_oversized_window_are_reported_honestly() {
    use sim::identify::{IdentifyOptions, identify};
    let data = exact_multisine(6.0);
    // no validation part: the validation is missing, never 0
    let options = IdentifyOptions {
        validation_fraction: 0.0,
        ..IdentifyOptions::default()
    };
    let id = identify(GeneratedRobot::Ur5, std::slice::from_ref(&data), &options)
        .expect("exact data identifies");
    assert!(id.validation.is_none() && id.nominal_validation.is_none());
    assert!(
        sim::identify::report::summary(&id).contains("no validation samples"),
        "{}",
        sim::identify::report::summary(&id)
    );
    // exact data (residuals at the smoothing error only) recovers the file's β closely
    let beta = GeneratedRobot::Ur5.nominal_base_parameters();
    let scale = beta.iter().fold(0.0f64, |m, b| m.max(b.abs()));
    let worst = id
        .estimate
        .beta
        .iter()
        .zip(beta)
        .fold(0.0f64, |m, (e, b)| m.max((e - b).abs()));
    assert!(worst < 1e-3 * scale, "worst |β̂ − β| {worst:e} of {scale}");
    // a window longer than the recording is an error naming --window
    let options = IdentifyOptions {
        window: 100.0,
        ..IdentifyOptions::default()
    };
    let err = identify(GeneratedRobot::Ur5, &[data], &options)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("--window") && err.contains("does not fit"),
        "{err}"
    );
}
