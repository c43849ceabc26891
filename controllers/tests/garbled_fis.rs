//! Property test over garbled `.fis` texts (random byte edits, NaN/inf/1e308/−0 and huge
//! counts in place of numbers, deleted and duplicated lines, truncation; see
//! `tests/fuzz/mutate.rs`): the parser never panics or aborts, its errors name the file, and
//! a system it accepts evaluates without panicking at the corners and the middle of its ranges.
//!
//! Cases: 512 per seed text (2 seeds).

#[path = "../../tests/fuzz/mutate.rs"]
mod mutate;

use controllers::fuzzy::{RuleTable, SugenoSystem, TableScheduler};
use proptest::prelude::*;

/// MATLAB-style system with OR, NOT, weights, `trapmf` and `gaussmf`.
const SMALL_FIS: &str = "\
[System]
Name='t'
Type='sugeno'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=2
AndMethod='min'
OrMethod='max'
ImpMethod='prod'
AggMethod='sum'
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

fn check(text: &str) -> Result<(), TestCaseError> {
    match SugenoSystem::from_fis_str(text, "garbled.fis") {
        Ok(fis) => {
            // an accepted system evaluates without panicking at the corners and the middle
            let lo: Vec<f64> = fis.inputs.iter().map(|i| i.range[0]).collect();
            let hi: Vec<f64> = fis.inputs.iter().map(|i| i.range[1]).collect();
            let mid: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| 0.5 * (a + b)).collect();
            for x in [&lo, &hi, &mid] {
                let _ = fis.eval(x);
            }
        }
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(msg.starts_with("garbled.fis"), "{msg}");
            if let Some(line) = e.line {
                prop_assert!(line >= 1, "{msg}");
            }
        }
    }
    Ok(())
}

fn written_fis() -> String {
    let table = TableScheduler::new(RuleTable::default(), [0.0, 0.1, 0.3, 0.7, 1.0])
        .expect("valid singletons");
    table.to_sugeno_system().to_fis_string()
}

proptest! {
    #![proptest_config(mutate::config(512))]

    #[test]
    fn garbled_small_fis_is_an_error_naming_the_file_never_a_panic(
        text in mutate::garbled_text(SMALL_FIS)
    ) {
        check(&text)?;
    }

    #[test]
    fn garbled_written_fis_is_an_error_naming_the_file_never_a_panic(
        text in mutate::garbled_text(&written_fis())
    ) {
        check(&text)?;
    }
}
