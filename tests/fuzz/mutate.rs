//! Garbling of valid input files for the property tests of the robot, scenario, `.fis` and
//! `sim dynamics` readers: random byte edits, numbers replaced by NaN/inf/1e308/−0 and other
//! edge values, deleted, duplicated (so: duplicated keys) and truncated lines, inserted text.
//!
//! Not a module of the `tests` crate: each crate's property test includes this file with
//! `#[path = "../../tests/fuzz/mutate.rs"] mod mutate;` (it needs only `proptest`).

#![allow(dead_code)]

use proptest::prelude::*;

/// Numbers that break naive validation: non-finite, extreme, signed zero, subnormal, huge
/// counts, and words TOML or JSON do or do not accept as numbers.
pub const EDGE_NUMBERS: &[&str] = &[
    "nan",
    "NaN",
    "inf",
    "-inf",
    "+inf",
    "1e308",
    "-1e308",
    "1.8e308",
    "1e200",
    "-0.0",
    "-0",
    "0",
    "0.0",
    "5e-324",
    "1e-320",
    "1e-310",
    "-1",
    "1",
    "1e6",
    "18446744073709551615",
    "18446744073709551616",
    "1000000000000",
    "9223372036854775807",
    "1e",
    ".",
    "",
];

/// One edit of a text. Indices are reduced modulo the size of what they index.
#[derive(Clone, Debug)]
pub enum Mutation {
    /// Overwrite one byte.
    Byte {
        /// Byte index.
        at: usize,
        /// New byte (may make the text invalid UTF-8).
        byte: u8,
    },
    /// Replace one number of the text (a run of digits, signs, `.`, `e`) by `value`.
    Number {
        /// Which number.
        which: usize,
        /// Replacement text.
        value: String,
    },
    /// Delete a line.
    DeleteLine(usize),
    /// Repeat a line right after itself (duplicated key, section or rule).
    DuplicateLine(usize),
    /// Cut the text at a byte index.
    Truncate(usize),
    /// Insert text at a byte index.
    Insert {
        /// Byte index.
        at: usize,
        /// What to insert.
        text: String,
    },
}

fn number_text() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => proptest::sample::select(EDGE_NUMBERS).prop_map(str::to_string),
        1 => any::<f64>().prop_map(|v| format!("{v:?}")),
        1 => any::<i64>().prop_map(|v| v.to_string()),
    ]
}

fn insert_text() -> impl Strategy<Value = String> {
    prop_oneof![
        number_text(),
        proptest::sample::select(
            &[
                "\n", "\0", "\"", "'", "[", "]", "{", "}", "=", ",", ":", "\n[x]\n", "\u{202e}",
                "\r\n", "\\", "#", "%",
            ][..]
        )
        .prop_map(str::to_string),
        "[ -~]{0,12}",
    ]
}

/// Any one mutation.
pub fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Mutation::Byte { at, byte }),
        (any::<usize>(), number_text())
            .prop_map(|(which, value)| Mutation::Number { which, value }),
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), insert_text()).prop_map(|(at, text)| Mutation::Insert { at, text }),
    ]
}

/// Byte ranges of the numbers in `text`.
fn numbers(text: &[u8]) -> Vec<(usize, usize)> {
    let is_num = |b: u8| b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.' | b'e' | b'E');
    let mut out = Vec::new();
    let mut i = 0;
    while i < text.len() {
        if is_num(text[i]) && (i == 0 || !text[i - 1].is_ascii_alphanumeric()) {
            let start = i;
            while i < text.len() && is_num(text[i]) {
                i += 1;
            }
            if text[start..i].iter().any(u8::is_ascii_digit) {
                out.push((start, i));
            }
        } else {
            i += 1;
        }
    }
    out
}

fn lines(text: &[u8]) -> Vec<Vec<u8>> {
    text.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect()
}

/// `text` with `m` applied.
pub fn apply_one(text: &[u8], m: &Mutation) -> Vec<u8> {
    let mut t = text.to_vec();
    match m {
        Mutation::Byte { at, byte } => {
            if !t.is_empty() {
                let i = at % t.len();
                t[i] = *byte;
            }
        }
        Mutation::Number { which, value } => {
            let nums = numbers(&t);
            if !nums.is_empty() {
                let (a, b) = nums[which % nums.len()];
                t.splice(a..b, value.bytes());
            }
        }
        Mutation::DeleteLine(k) => {
            let mut ls = lines(&t);
            let i = k % ls.len();
            ls.remove(i);
            t = ls.join(&b'\n');
        }
        Mutation::DuplicateLine(k) => {
            let mut ls = lines(&t);
            let i = k % ls.len();
            let line = ls[i].clone();
            ls.insert(i, line);
            t = ls.join(&b'\n');
        }
        Mutation::Truncate(at) => {
            let i = at % (t.len() + 1);
            t.truncate(i);
        }
        Mutation::Insert { at, text } => {
            let i = at % (t.len() + 1);
            t.splice(i..i, text.bytes());
        }
    }
    t
}

/// `text` garbled by one to four mutations (as bytes: the result may not be UTF-8).
pub fn garbled(text: &str) -> impl Strategy<Value = Vec<u8>> + use<> {
    let base = text.as_bytes().to_vec();
    proptest::collection::vec(mutation(), 1..=4)
        .prop_map(move |ms| ms.iter().fold(base.clone(), |t, m| apply_one(&t, m)))
}

/// [`garbled`], as text (invalid UTF-8 replaced by U+FFFD) for readers that take `&str`.
pub fn garbled_text(text: &str) -> impl Strategy<Value = String> + use<> {
    garbled(text).prop_map(|b| String::from_utf8_lossy(&b).into_owned())
}

/// Proptest settings of these tests: `cases` cases, no regression files in the source tree.
pub fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}
