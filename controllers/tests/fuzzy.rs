//! Properties of the K1 scheduler (docs/controllers.md §3, §7 oracles) and the `.fis` reader/writer.

mod common;

use common::Rng;
use controllers::DOF;
use controllers::fuzzy::{
    FIS_MAX_INPUTS, FIS_MAX_MFS, FIS_MAX_PARAMS, FIS_MAX_RULES, FuzzyGainScheduler, GainSurface,
    OutputLabel, RuleTable, SugenoSystem, TERMS, TableScheduler, UniformPartition,
};

const K1_MIN: [f64; DOF] = [4.75, 4.0, 4.5, 4.5, 4.5, 4.5];
const K1_MAX: [f64; DOF] = [19.0, 16.0, 18.0, 18.0, 18.0, 18.0];
const S: [f64; DOF] = [0.05; DOF];
const D: [f64; DOF] = [0.5; DOF];

fn default_scheduler() -> FuzzyGainScheduler {
    FuzzyGainScheduler::new(
        GainSurface::Table(TableScheduler::default()),
        &S,
        &D,
        &K1_MIN,
        &K1_MAX,
    )
    .unwrap()
}

/// Normalised grid on [−1.2, 1.2] (beyond the universe, to exercise the clamp), step 0.01.
fn grid() -> impl Iterator<Item = f64> + Clone {
    (-120..=120).map(|k| k as f64 / 100.0)
}

#[test]
fn firing_strengths_sum_to_one_on_and_beyond_the_universe() {
    let table = TableScheduler::default();
    for x in grid() {
        for y in grid() {
            let w = table.firing_strengths(x, y);
            let sum: f64 = w.iter().flatten().sum();
            assert!((sum - 1.0).abs() < 1e-14, "Σw = {sum} at ({x}, {y})");
            assert!(
                w.iter().flatten().filter(|&&v| v > 0.0).count() <= 4,
                "more than 4 rules fire"
            );
        }
    }
}

#[test]
fn sparse_inference_equals_dense_weighted_average() {
    let table = TableScheduler::default();
    let rules = RuleTable::default();
    for x in grid() {
        for y in grid() {
            let w = table.firing_strengths(x, y);
            let mut num = 0.0;
            for a in 0..TERMS {
                for b in 0..TERMS {
                    num += w[a][b] * table.singletons()[rules.0[a][b].index()];
                }
            }
            assert!((table.eval(x, y) - num).abs() < 1e-14);
        }
    }
}

/// The rule table of docs/controllers.md §3 as fractions of the gain range (rows: s in NB … PB, columns: ṡ),
/// typed in from docs/controllers.md §3: VS = 0, S = ¼, ME = ½, L = ¾, VL = 1.
const TABLE: [[f64; TERMS]; TERMS] = [
    [1.0, 1.0, 0.75, 0.5, 0.25],
    [1.0, 0.75, 0.5, 0.25, 0.0],
    [0.5, 0.25, 0.0, 0.25, 0.5],
    [0.0, 0.25, 0.5, 0.75, 1.0],
    [0.25, 0.5, 0.75, 1.0, 1.0],
];

/// k1 by hand: clamp the normalised inputs to [−1, 1], find the cell between rule centres
/// (−1, −½, 0, ½, 1) and interpolate the four corner consequents bilinearly (what product
/// t-norm + weighted average over triangles of a uniform partition reduces to).
fn bilinear_k1(i: usize, s: f64, s_dot: f64) -> f64 {
    let cell = |v: f64| {
        let v = v.clamp(-1.0, 1.0);
        let k = (((v + 1.0) / 0.5).floor() as usize).min(TERMS - 2);
        (k, (v - (-1.0 + 0.5 * k as f64)) / 0.5)
    };
    let ((a, u), (b, w)) = (cell(s / S[i]), cell(s_dot / D[i]));
    let z = (1.0 - u) * (1.0 - w) * TABLE[a][b]
        + u * (1.0 - w) * TABLE[a + 1][b]
        + (1.0 - u) * w * TABLE[a][b + 1]
        + u * w * TABLE[a + 1][b + 1];
    K1_MIN[i] + (K1_MAX[i] - K1_MIN[i]) * z
}

#[test]
fn scheduled_gain_is_the_bilinear_interpolation_of_the_rule_table() {
    // Not implied by the output clamp to [k1_min, k1_max]: the value itself, on a grid that
    // crosses every cell and the clamp of the inputs, and at random points.
    let f = default_scheduler();
    let mut rng = Rng::new(7);
    for i in 0..DOF {
        let tol = 1e-12 * (K1_MAX[i] - K1_MIN[i]);
        let check = |s: f64, sd: f64| {
            let (k, e) = (f.k1(i, s, sd), bilinear_k1(i, s, sd));
            assert!(
                (k - e).abs() <= tol,
                "joint {}: k1({s}, {sd}) = {k}, bilinear {e}",
                i + 1
            );
        };
        for x in grid() {
            for y in grid() {
                check(x * S[i], y * D[i]);
            }
        }
        for _ in 0..2000 {
            check(rng.uniform(-1.5, 1.5) * S[i], rng.uniform(-1.5, 1.5) * D[i]);
        }
        // Far outside the universe the inputs saturate at its edge.
        for &(s, sd) in &[
            (1e300, -10.0),
            (-7.0, 1e300),
            (-1e300, -1e300),
            (0.03, -0.0),
        ] {
            check(s, sd);
        }
        // NaN is a caller bug; the gain stays in range rather than propagating it.
        for &(s, sd) in &[(f64::NAN, 0.0), (0.0, f64::NAN), (f64::NAN, f64::NAN)] {
            let k = f.k1(i, s, sd);
            assert!(k >= K1_MIN[i] && k <= K1_MAX[i], "k1({s}, {sd}) = {k}");
        }
    }
}

#[test]
fn docs_section_7_oracles() {
    let f = default_scheduler();
    let label = |i: usize, l: OutputLabel| {
        K1_MIN[i] + (K1_MAX[i] - K1_MIN[i]) * [0.0, 0.25, 0.5, 0.75, 1.0][l.index()]
    };
    for i in 0..DOF {
        let at = |x: f64, y: f64| f.k1(i, x * S[i], y * D[i]);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(
            close(at(0.0, 0.0), label(i, OutputLabel::VerySmall)),
            "F(0,0) = VS"
        );
        assert!(
            close(at(1.0, 1.0), label(i, OutputLabel::VeryLarge)),
            "F(1,1) = VL"
        );
        assert!(
            close(at(-1.0, -1.0), label(i, OutputLabel::VeryLarge)),
            "F(-1,-1) = VL"
        );
        assert!(
            close(at(-1.0, 1.0), label(i, OutputLabel::Small)),
            "F(-1,1) = S"
        );
        assert!(
            close(at(-0.5, 1.0), label(i, OutputLabel::VerySmall)),
            "F(-0.5,1) = VS"
        );
        // The design principle: moving away from the surface gets more gain than approaching it.
        for m in [0.2, 0.5, 0.8, 1.0] {
            assert!(at(m, m) > at(m, -m) && at(-m, -m) > at(-m, m));
        }
    }
}

#[test]
fn rule_table_symmetry_gives_point_symmetric_surface() {
    assert!(RuleTable::default().is_point_symmetric());
    let f = default_scheduler();
    for i in 0..DOF {
        for x in grid() {
            for y in grid() {
                let (s, sd) = (x * S[i], y * D[i]);
                assert!(
                    (f.k1(i, -s, -sd) - f.k1(i, s, sd)).abs() < 1e-12,
                    "F(-s,-ṡ) ≠ F(s,ṡ) at ({x}, {y})"
                );
            }
        }
    }
    // An asymmetric table breaks it, so the check is not vacuous.
    let mut skew = RuleTable::default();
    skew.0[0][0] = OutputLabel::Medium;
    assert!(!skew.is_point_symmetric());
}

#[test]
fn surface_is_continuous_across_membership_boundaries() {
    // Bilinear between cell corners, so the jump over 2h is at most 2h·(slope ≤ 2·range per
    // normalised unit in each input) — check at every boundary and cell interior point.
    let f = default_scheduler();
    let h = 1e-9;
    let range = K1_MAX[0] - K1_MIN[0];
    for xb in [-1.0, -0.5, 0.0, 0.5, 1.0] {
        for y in grid() {
            let jump_s =
                (f.k1(0, (xb + h) * S[0], y * D[0]) - f.k1(0, (xb - h) * S[0], y * D[0])).abs();
            let jump_sd =
                (f.k1(0, y * S[0], (xb + h) * D[0]) - f.k1(0, y * S[0], (xb - h) * D[0])).abs();
            assert!(
                jump_s <= 4.0 * range * 2.0 * h + 1e-12 && jump_sd <= 4.0 * range * 2.0 * h + 1e-12
            );
        }
    }
}

#[test]
fn memberships_of_the_partition_are_the_note_triangles() {
    // μ_k(x) = max(0, 1 − |x − c_k|/0.5), c = (−1, −½, 0, ½, 1), with x clamped to [−1, 1].
    for x in grid() {
        let xc = x.clamp(-1.0, 1.0);
        let mu = UniformPartition::memberships(x);
        for (k, &m) in mu.iter().enumerate() {
            let c = -1.0 + 0.5 * k as f64;
            assert!((m - (1.0 - (xc - c).abs() / 0.5).max(0.0)).abs() < 1e-15);
        }
    }
}

/// The scheduler of docs/controllers.md §3, written by hand in MATLAB's format (as `writeFIS` lays it out).
const HAND_WRITTEN_FIS: &str = "\
[System]
Name='fgstsm_k1'
Type='sugeno'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=25
AndMethod='prod'
OrMethod='probor'
ImpMethod='prod'
AggMethod='sum'
DefuzzMethod='wtaver'

[Input1]
Name='s'
Range=[-1 1]
NumMFs=5
MF1='NB':'trimf',[-1.5 -1 -0.5]
MF2='N':'trimf',[-1 -0.5 0]
MF3='ZO':'trimf',[-0.5 0 0.5]
MF4='P':'trimf',[0 0.5 1]
MF5='PB':'trimf',[0.5 1 1.5]

[Input2]
Name='sdot'
Range=[-1 1]
NumMFs=5
MF1='NB':'trimf',[-1.5 -1 -0.5]
MF2='N':'trimf',[-1 -0.5 0]
MF3='ZO':'trimf',[-0.5 0 0.5]
MF4='P':'trimf',[0 0.5 1]
MF5='PB':'trimf',[0.5 1 1.5]

[Output1]
Name='k1'
Range=[0 1]
NumMFs=5
MF1='VS':'constant',[0]
MF2='S':'constant',[0.25]
MF3='ME':'constant',[0.5]
MF4='L':'constant',[0.75]
MF5='VL':'constant',[1]

[Rules]
1 1, 5 (1) : 1
1 2, 5 (1) : 1
1 3, 4 (1) : 1
1 4, 3 (1) : 1
1 5, 2 (1) : 1
2 1, 5 (1) : 1
2 2, 4 (1) : 1
2 3, 3 (1) : 1
2 4, 2 (1) : 1
2 5, 1 (1) : 1
3 1, 3 (1) : 1
3 2, 2 (1) : 1
3 3, 1 (1) : 1
3 4, 2 (1) : 1
3 5, 3 (1) : 1
4 1, 1 (1) : 1
4 2, 2 (1) : 1
4 3, 3 (1) : 1
4 4, 4 (1) : 1
4 5, 5 (1) : 1
5 1, 2 (1) : 1
5 2, 3 (1) : 1
5 3, 4 (1) : 1
5 4, 5 (1) : 1
5 5, 5 (1) : 1
";

#[test]
fn hand_written_fis_reproduces_the_built_in_table() {
    let fis = SugenoSystem::from_fis_str(HAND_WRITTEN_FIS, "hand.fis").unwrap();
    fis.check_normalized_scheduler("hand.fis").unwrap();
    let table = TableScheduler::default();
    assert_eq!(
        fis,
        table.to_sugeno_system(),
        "parsed system differs from the table's"
    );
    for x in grid() {
        for y in grid() {
            assert!(
                (fis.eval2(x, y) - table.eval(x, y)).abs() < 1e-14,
                "at ({x}, {y})"
            );
        }
    }
    // And through the per-joint scheduler.
    let from_fis =
        FuzzyGainScheduler::new(GainSurface::Fis(fis), &S, &D, &K1_MIN, &K1_MAX).unwrap();
    let from_table = default_scheduler();
    for i in 0..DOF {
        for (s, sd) in [(0.0, 0.0), (0.013, -0.2), (-0.04, -0.7), (0.2, 3.0)] {
            assert!((from_fis.k1(i, s, sd) - from_table.k1(i, s, sd)).abs() < 1e-12);
        }
    }
}

#[test]
fn written_fis_round_trips() {
    let singletons = [0.0, 0.1, 0.3, 0.7, 1.0];
    let table = TableScheduler::new(RuleTable::default(), singletons).unwrap();
    let text = table.to_sugeno_system().to_fis_string();
    let back = SugenoSystem::from_fis_str(&text, "written.fis").unwrap();
    assert_eq!(back, table.to_sugeno_system());
    for x in grid().step_by(7) {
        for y in grid().step_by(7) {
            assert!((back.eval2(x, y) - table.eval(x, y)).abs() < 1e-14);
        }
    }
}

#[test]
fn fis_or_not_weights_and_gaussians_follow_matlab_semantics() {
    let text = "\
[System]
Name='t'
Type='sugeno'
NumInputs=2
NumOutputs=1
NumRules=2
AndMethod='min'
OrMethod='max'
DefuzzMethod='wtaver'
[Input1]
Name='a'
Range=[0 1]
NumMFs=1
MF1='hi':'trapmf',[0 1 1 1]
[Input2]
Name='b'
Range=[-1 1]
NumMFs=1
MF1='z':'gaussmf',[0.5 0]
[Output1]
Name='y'
Range=[0 10]
NumMFs=2
MF1='lo':'constant',[2]
MF2='hi':'constant',[8]
[Rules]
1 -1, 2 (0.5) : 2
1 0, 1 (1) : 1
";
    let fis = SugenoSystem::from_fis_str(text, "t.fis").unwrap();
    // a = 0.5 → μ_hi = 0.5; b = 0 → μ_z = 1, NOT → 0. Rule 1: max(0.5, 0)·0.5 = 0.25 → 8;
    // rule 2: 0.5 → 2. Weighted average (0.25·8 + 0.5·2)/0.75 = 4.
    assert!((fis.eval2(0.5, 0.0) - 4.0).abs() < 1e-12);
    // Inputs are clamped to the declared range: a = 7 acts as a = 1.
    assert_eq!(fis.eval2(7.0, 0.3), fis.eval2(1.0, 0.3));
    // No rule fires (a = 0): MATLAB returns the middle of the output range.
    assert_eq!(fis.eval2(0.0, 0.0), 5.0);
}

/// Parses `text` and returns the error's line number and message.
fn fis_error(text: &str) -> (Option<usize>, String) {
    let err = SugenoSystem::from_fis_str(text, "bad.fis").unwrap_err();
    (err.line, err.to_string())
}

#[test]
fn unsupported_fis_features_name_the_line() {
    let replace = |from: &str, to: &str| {
        assert!(HAND_WRITTEN_FIS.contains(from));
        HAND_WRITTEN_FIS.replacen(from, to, 1)
    };
    let cases = [
        (replace("Type='sugeno'", "Type='mamdani'"), 3, "sugeno"),
        (
            replace("MF3='ME':'constant',[0.5]", "MF3='ME':'linear',[0 0 0.5]"),
            40,
            "first-order",
        ),
        (
            replace("MF2='N':'trimf',[-1 -0.5 0]", "MF2='N':'gbellmf',[1 2 0]"),
            19,
            "gbellmf",
        ),
        (
            replace("DefuzzMethod='wtaver'", "DefuzzMethod='centroid'"),
            12,
            "DefuzzMethod",
        ),
        (
            replace("AndMethod='prod'", "AndMethod='myand'"),
            8,
            "AndMethod",
        ),
        (
            replace("1 3, 4 (1) : 1", "1 6, 4 (1) : 1"),
            47,
            "rule uses 6",
        ),
        (
            replace("1 3, 4 (1) : 1", "1 3, 9 (1) : 1"),
            47,
            "consequent",
        ),
        (replace("1 3, 4 (1) : 1", "1 3, 4 (1.5) : 1"), 47, "weight"),
        (
            replace("1 3, 4 (1) : 1", "1 3, 4 (1) : 3"),
            47,
            "connective",
        ),
        (
            replace("1 3, 4 (1) : 1", "1 3 4 1 1"),
            47,
            "expected a rule",
        ),
        (replace("Range=[-1 1]", "Range=[1 -1]"), 16, "Range"),
        (
            replace("Version=2.0", "TypeReductionMethod='karnikmendel'"),
            4,
            "unsupported [System] key",
        ),
        (
            replace("NumMFs=5\nMF1='NB'", "NumMFs=5\nfoo\nMF1='NB'"),
            18,
            "key=value",
        ),
        (
            replace("[Rules]", "[Output2]\nName='x'\n[Rules]"),
            44,
            "only one output",
        ),
    ];
    for (text, line, needle) in cases {
        let (got_line, message) = fis_error(&text);
        assert_eq!(got_line, Some(line), "{message}");
        assert!(message.contains(needle), "'{message}' lacks '{needle}'");
        assert!(
            message.starts_with(&format!("bad.fis:{line}: ")),
            "{message}"
        );
    }
    // Structural errors without a single line still name the file.
    let (line, message) = fis_error(&HAND_WRITTEN_FIS.replace("[Input2]", "[Input3]"));
    assert!(line.is_some() || message.contains("Input2"), "{message}");
    let (_, message) = fis_error(&replace("NumRules=25", "NumRules=24"));
    assert!(message.contains("NumRules=24"), "{message}");
}

#[test]
fn fis_num_inputs_u64_max_or_1e12_is_an_error_not_a_capacity_overflow() {
    let replace = |from: &str, to: &str| {
        assert!(HAND_WRITTEN_FIS.contains(from));
        HAND_WRITTEN_FIS.replacen(from, to, 1)
    };
    let many_rules = format!("{HAND_WRITTEN_FIS}{}", "1 1, 5 (1) : 1\n".repeat(70_000));
    let cases = [
        // usize::MAX: `Vec::with_capacity` panicked with "capacity overflow"
        (
            replace("NumInputs=2", "NumInputs=18446744073709551615"),
            5,
            "NumInputs=18446744073709551615 exceeds the limit 32",
        ),
        // 10¹²: tried to allocate 64 TB and aborted
        (
            replace("NumInputs=2", "NumInputs=1000000000000"),
            5,
            "NumInputs=1000000000000 exceeds the limit 32",
        ),
        // beyond u64
        (
            replace("NumInputs=2", "NumInputs=99999999999999999999999"),
            5,
            "exceeds the limit 32",
        ),
        (
            replace("NumOutputs=1", "NumOutputs=18446744073709551615"),
            6,
            "exceeds the limit",
        ),
        (
            replace("NumRules=25", "NumRules=18446744073709551615"),
            7,
            "NumRules=18446744073709551615 exceeds the limit 65536",
        ),
        (
            replace("NumMFs=5", "NumMFs=1000000000000"),
            17,
            "NumMFs=1000000000000 exceeds the limit 256",
        ),
        (
            replace(
                "MF1='NB':'trimf',[-1.5 -1 -0.5]",
                &format!("MF1='NB':'trimf',[{}]", "0 ".repeat(17)),
            ),
            18,
            "more than 16 numbers",
        ),
        (
            many_rules,
            (HAND_WRITTEN_FIS.lines().count() + 1 + FIS_MAX_RULES - 25),
            "more than 65536 rules",
        ),
    ];
    for (text, line, needle) in cases {
        let (got_line, message) = fis_error(&text);
        assert!(message.contains(needle), "'{message}' lacks '{needle}'");
        assert_eq!(got_line, Some(line), "{message}");
        assert!(
            message.starts_with(&format!("bad.fis:{line}: ")),
            "{message}"
        );
    }
    const { assert!(FIS_MAX_INPUTS >= 2 && FIS_MAX_MFS >= 5 && FIS_MAX_PARAMS >= 4) };
}

#[test]
fn scheduler_rejects_fis_outputs_outside_unit_interval() {
    let text = HAND_WRITTEN_FIS.replace("MF5='VL':'constant',[1]", "MF5='VL':'constant',[19]");
    let fis = SugenoSystem::from_fis_str(&text, "raw.fis").unwrap();
    let err = fis.check_normalized_scheduler("raw.fis").unwrap_err();
    assert!(err.to_string().contains("[0, 1]"), "{err}");
    assert!(FuzzyGainScheduler::new(GainSurface::Fis(fis), &S, &D, &K1_MIN, &K1_MAX).is_err());
}
