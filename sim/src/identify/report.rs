//! Outputs of `sim identify`: `parameters.csv`, `identification.json` and `report.md`.

use std::fmt::Write as _;
use std::path::Path;

use controllers::DOF;

use super::Identification;
use crate::SimError;

/// Relative standard deviation of β̂_b in % (100·σ/|β̂|); `None` when β̂_b is 0.
fn relative_std(beta: f64, std: f64) -> Option<f64> {
    (beta != 0.0).then(|| 100.0 * std / beta.abs())
}

fn write(path: &Path, text: &str) -> Result<(), SimError> {
    std::fs::write(path, text).map_err(|source| SimError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes the three files into `dir` (created if missing).
///
/// # Errors
/// [`SimError::Write`].
pub fn write_identification(dir: &Path, id: &Identification) -> Result<(), SimError> {
    std::fs::create_dir_all(dir).map_err(|source| SimError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    let names = id.robot.base_parameter_names();
    let nominal = id.robot.nominal_base_parameters();
    let e = &id.estimate;
    let mut csv = String::from("index,parameter,estimate,std,relative_std_percent,nominal\n");
    for b in 0..names.len() {
        let rel = relative_std(e.beta[b], e.std[b]).map_or(String::new(), |r| format!("{r}"));
        writeln!(
            csv,
            "{},{},{},{},{rel},{}",
            b + 1,
            names[b],
            e.beta[b],
            e.std[b],
            nominal[b]
        )
        .expect("string write");
    }
    write(&dir.join("parameters.csv"), &csv)?;
    let json = serde_json::json!({
        "robot": id.robot.name(),
        "recordings": id.recordings,
        "sample_period_s": id.sample_period,
        "window_s": id.options.window,
        "window_half_width_samples": id.half_width,
        "stride_samples": id.stride,
        "validation_fraction": id.options.validation_fraction,
        "estimation_samples": e.samples,
        "validation_samples": id.validation_samples,
        "condition_number": e.condition,
        "joint_residual_std_Nm": e.joint_sigma,
        "base_parameters": (0..names.len()).map(|b| serde_json::json!({
            "name": names[b],
            "estimate": e.beta[b],
            "std": e.std[b],
            "relative_std_percent": relative_std(e.beta[b], e.std[b]),
            "nominal": nominal[b],
        })).collect::<Vec<_>>(),
        "validation": match (&id.validation, &id.nominal_validation) {
            (Some(v), Some(n)) => serde_json::json!({
                "relative_error": v.relative_error,
                "joint_relative_error": v.joint_relative_error,
                "joint_rms_Nm": v.joint_rms,
                "nominal_relative_error": n.relative_error,
                "nominal_joint_rms_Nm": n.joint_rms,
            }),
            _ => serde_json::Value::Null,
        },
        "grouping": id.robot.base_parameter_grouping(),
        "physical": id.physical.as_ref().map(|(set, prediction)| serde_json::json!({
            "standard_parameter_names": standard_names(id),
            "standard_parameters": set.pi,
            "base_parameters": set.beta,
            "worst_deviation_sigma": set.worst_deviation,
            "weighted_residual": set.weighted_residual,
            "pseudo_inertia_min_eigenvalue": set.min_eigenvalue,
            "validation_relative_error": prediction.as_ref().map(|p| p.relative_error),
            "validation_joint_rms_Nm": prediction.as_ref().map(|p| p.joint_rms),
            "final_relative_step": set.final_relative_step,
        })),
    });
    let text = serde_json::to_string_pretty(&json).unwrap_or_default() + "\n";
    write(&dir.join("identification.json"), &text)?;
    write(&dir.join("report.md"), &markdown(id))
}

fn standard_names(id: &Identification) -> Vec<String> {
    let n = id.physical.as_ref().map_or(0, |(set, _)| set.pi.len());
    let links = DOF * codegen::regressor::LINK_PARAMETERS;
    (0..n)
        .map(|k| {
            let layout = codegen::regressor::ParameterLayout { drive: n > links };
            layout.name(k)
        })
        .collect()
}

/// The human-readable summary (also what the binary prints, without the parameter table).
pub fn summary(id: &Identification) -> String {
    let e = &id.estimate;
    let mut s = String::new();
    writeln!(
        s,
        "{} base parameters of {} from {} samples (window {} samples, stride {}), condition number {:.3e}",
        e.beta.len(),
        id.robot.name(),
        e.samples,
        2 * id.half_width + 1,
        id.stride,
        e.condition
    )
    .expect("string write");
    let joints = |v: &[f64; DOF]| {
        v.iter()
            .map(|x| format!("{x:.3e}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    writeln!(
        s,
        "residual std per joint (N·m): {}",
        joints(&e.joint_sigma)
    )
    .expect("write");
    match (&id.validation, &id.nominal_validation) {
        (Some(v), Some(n)) => writeln!(
            s,
            "validation ({} samples): relative error {:.4} (robot file's β: {:.4}); RMS per joint (N·m): {}",
            id.validation_samples,
            v.relative_error,
            n.relative_error,
            joints(&v.joint_rms)
        ),
        _ => writeln!(s, "validation: — (no validation samples)"),
    }
    .expect("write");
    if let Some((set, prediction)) = &id.physical {
        writeln!(
            s,
            "physically consistent set: β within {:.2} σ of the estimate (weighted residual {:.2}), \
             smallest pseudo-inertia eigenvalue {:.3e} kg·m², last relative step {:.1e}; \
             validation relative error {}",
            set.worst_deviation,
            set.weighted_residual,
            set.min_eigenvalue.iter().copied().fold(f64::INFINITY, f64::min),
            set.final_relative_step,
            prediction
                .as_ref()
                .map_or("—".to_string(), |p| format!("{:.4}", p.relative_error))
        )
        .expect("write");
    }
    s
}

fn markdown(id: &Identification) -> String {
    let e = &id.estimate;
    let names = id.robot.base_parameter_names();
    let nominal = id.robot.nominal_base_parameters();
    let mut s = String::from("# Identified base parameters\n\n");
    s.push_str(&summary(id).replace('\n', "\n\n"));
    s.push_str("| β | starts from | estimate | std | rel. std (%) | robot file |\n|---|---|---|---|---|---|\n");
    for b in 0..names.len() {
        let rel = relative_std(e.beta[b], e.std[b]).map_or("—".into(), |r| format!("{r:.2}"));
        writeln!(
            s,
            "| β{} | {} | {:.6e} | {:.2e} | {rel} | {:.6e} |",
            b + 1,
            names[b],
            e.beta[b],
            e.std[b],
            nominal[b]
        )
        .expect("write");
    }
    s.push_str("\n## Grouping\n\n```\n");
    s.push_str(id.robot.base_parameter_grouping());
    s.push_str("```\n");
    s
}
