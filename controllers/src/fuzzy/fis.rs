//! Zero-order Sugeno systems in MATLAB's `.fis` text format (`readfis`/`writeFIS`): parser, evaluator, writer.
//!
//! Supported subset (anything else is rejected with an error naming the line):
//!
//! * `[System]`: `Type='sugeno'`, `NumOutputs=1`, `AndMethod` ∈ {`prod`, `min`}, `OrMethod` ∈
//!   {`probor`, `max`}, `DefuzzMethod` ∈ {`wtaver`, `wtsum`}; `ImpMethod` (`prod`/`min`) and
//!   `AggMethod` (`sum`/`max`/`probor`) are accepted and, as in MATLAB's Sugeno inference,
//!   have no effect on constant outputs. `Name`, `Version`, `NumInputs`, `NumRules` as usual.
//! * `[InputK]`: `Name`, `Range=[lo hi]`, `NumMFs`, `MFj='name':'type',[params]` with type
//!   `trimf` (3 params), `trapmf` (4) or `gaussmf` (`[σ c]`).
//! * `[Output1]`: `Name`, `Range`, `NumMFs`, `MFj='name':'constant',[z]` (zero order only;
//!   `linear` outputs are first-order Sugeno and rejected).
//! * `[Rules]`: `a1 a2 …, c (w) : k` with `a_j` the MF index of input j (0 = don't care,
//!   negative = NOT), `c` the output MF, weight `w ∈ [0, 1]`, connective `k` = 1 (AND) or 2 (OR).
//!
//! Evaluation follows `evalfis`: inputs are clamped to their declared range; a rule fires with
//! `w·T(μ…)` (T the AND or OR operator); the output is `Σ w z / Σ w` (`wtaver`, or the middle
//! of the output range when no rule fires) or `Σ w z` (`wtsum`). Lines that are empty or start
//! with `%` or `#` are ignored.
//!
//! Limits (checked before anything is allocated, each error naming the line): `NumInputs` ≤
//! [`MAX_INPUTS`] (32), `NumMFs` ≤ [`MAX_MFS`] (256) per variable, `NumRules` and the rules
//! listed ≤ [`MAX_RULES`] (65536), at most [`MAX_PARAMS`] (16) numbers in one `[…]` list.

use std::fmt::{self, Write as _};

use super::membership::{
    MembershipFunction, TERM_NAMES, TERMS, Trapezoid, Triangle, UniformPartition,
};
use super::rules::{OutputLabel, RuleTable};

/// Largest `NumInputs` accepted.
pub const MAX_INPUTS: usize = 32;
/// Largest `NumMFs` of one input or output.
pub const MAX_MFS: usize = 256;
/// Largest `NumRules`, and most rules a `[Rules]` section may list.
pub const MAX_RULES: usize = 65_536;
/// Most numbers in one bracketed list (`Range`, MF parameters).
pub const MAX_PARAMS: usize = 16;

/// A `.fis` text that cannot be read or uses an unsupported feature.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{origin}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct FisError {
    /// File name or other description of the text's source.
    pub origin: String,
    /// 1-based line number, when the problem is on one line.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

/// Membership function of a `.fis` input, including the MATLAB Gaussian.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InputMembership {
    /// `trimf` or `trapmf`.
    Piecewise(MembershipFunction),
    /// `gaussmf [σ c]`: `exp(−(x − c)²/(2σ²))`.
    Gaussian {
        /// Width σ (> 0).
        sigma: f64,
        /// Centre c.
        centre: f64,
    },
}

impl InputMembership {
    /// μ(x) ∈ [0, 1].
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        match *self {
            InputMembership::Piecewise(mf) => mf.eval(x),
            InputMembership::Gaussian { sigma, centre } => {
                let d = (x - centre) / sigma;
                (-0.5 * d * d).exp()
            }
        }
    }
}

/// One input variable: name, range and named membership functions.
#[derive(Clone, Debug, PartialEq)]
pub struct FisInput {
    /// Variable name.
    pub name: String,
    /// Declared range `[lo, hi]`; inputs are clamped to it.
    pub range: [f64; 2],
    /// Membership functions `(name, μ)`, 1-based in rule lines.
    pub mfs: Vec<(String, InputMembership)>,
}

/// The output variable: name, range and named constant singletons.
#[derive(Clone, Debug, PartialEq)]
pub struct FisOutput {
    /// Variable name.
    pub name: String,
    /// Declared range `[lo, hi]` (used only when no rule fires).
    pub range: [f64; 2],
    /// Constant outputs `(name, z)`, 1-based in rule lines.
    pub constants: Vec<(String, f64)>,
}

/// How a rule combines its antecedents.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Connective {
    /// AND (`: 1`), evaluated with the system's `AndMethod`.
    And,
    /// OR (`: 2`), evaluated with the system's `OrMethod`.
    Or,
}

/// One rule `IF x1 is A1 … THEN y = z_c` with weight w.
#[derive(Clone, Debug, PartialEq)]
pub struct FisRule {
    /// Per input: 0 = don't care, +k = MF k, −k = NOT MF k (1-based, as in the file).
    pub antecedents: Vec<i32>,
    /// Output constant index (0-based).
    pub consequent: usize,
    /// Rule weight in [0, 1].
    pub weight: f64,
    /// AND or OR.
    pub connective: Connective,
}

/// T-norm for AND.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AndMethod {
    /// Product.
    Prod,
    /// Minimum.
    Min,
}

/// S-norm for OR.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrMethod {
    /// Probabilistic sum `a + b − ab`.
    Probor,
    /// Maximum.
    Max,
}

/// Defuzzification of a Sugeno system.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Defuzzification {
    /// Weighted average `Σ w z / Σ w`.
    WeightedAverage,
    /// Weighted sum `Σ w z`.
    WeightedSum,
}

/// A zero-order Sugeno fuzzy inference system with one output.
#[derive(Clone, Debug, PartialEq)]
pub struct SugenoSystem {
    /// System name.
    pub name: String,
    /// Input variables.
    pub inputs: Vec<FisInput>,
    /// The output variable.
    pub output: FisOutput,
    /// Rules.
    pub rules: Vec<FisRule>,
    /// AND operator.
    pub and_method: AndMethod,
    /// OR operator.
    pub or_method: OrMethod,
    /// Defuzzification.
    pub defuzzification: Defuzzification,
}

impl SugenoSystem {
    /// Evaluates the system at `inputs` (one value per input variable; a missing value counts as
    /// 0, an extra one is ignored). Allocation-free.
    pub fn eval(&self, inputs: &[f64]) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for rule in &self.rules {
            let mut strength: Option<f64> = None;
            for (j, &a) in rule.antecedents.iter().enumerate() {
                if a == 0 {
                    continue;
                }
                // Indices are validated by the parser; a hand-built inconsistent system reads
                // a missing input or membership function as μ = 0 instead of panicking.
                let Some(var) = self.inputs.get(j) else {
                    continue;
                };
                let x = inputs.get(j).copied().unwrap_or(0.0);
                // (`clamp` would panic on an inverted or NaN range of a hand-built system.)
                let x = if x.is_nan() {
                    0.0
                } else {
                    x.max(var.range[0]).min(var.range[1])
                };
                let mu = var
                    .mfs
                    .get(a.unsigned_abs() as usize - 1)
                    .map_or(0.0, |(_, mf)| mf.eval(x));
                let mu = if a < 0 { 1.0 - mu } else { mu };
                strength = Some(match (strength, rule.connective) {
                    (None, _) => mu,
                    (Some(w), Connective::And) => match self.and_method {
                        AndMethod::Prod => w * mu,
                        AndMethod::Min => w.min(mu),
                    },
                    (Some(w), Connective::Or) => match self.or_method {
                        OrMethod::Probor => w + mu - w * mu,
                        OrMethod::Max => w.max(mu),
                    },
                });
            }
            let w = strength.unwrap_or(0.0) * rule.weight;
            num += w * self
                .output
                .constants
                .get(rule.consequent)
                .map_or(0.0, |c| c.1);
            den += w;
        }
        match self.defuzzification {
            Defuzzification::WeightedSum => num,
            Defuzzification::WeightedAverage if den > 0.0 => num / den,
            Defuzzification::WeightedAverage => 0.5 * (self.output.range[0] + self.output.range[1]),
        }
    }

    /// Two-input evaluation `F(x, y)` (see [`Self::eval`]).
    #[inline]
    pub fn eval2(&self, x: f64, y: f64) -> f64 {
        self.eval(&[x, y])
    }

    /// The built-in scheduler's surface as a Sugeno system: inputs `s`, `sdot` on [−1, 1] with the
    /// five uniform `trimf` terms NB … PB, output `k1` on [0, 1] with the given singletons.
    pub fn from_table(rules: &RuleTable, singletons: &[f64; TERMS]) -> Self {
        let input = |name: &str| FisInput {
            name: name.to_string(),
            range: [-1.0, 1.0],
            mfs: (0..TERMS)
                .map(|k| {
                    let mf = MembershipFunction::Triangle(UniformPartition::triangle(k));
                    (TERM_NAMES[k].to_string(), InputMembership::Piecewise(mf))
                })
                .collect(),
        };
        let output = FisOutput {
            name: "k1".to_string(),
            range: [0.0, 1.0],
            constants: OutputLabel::ALL
                .iter()
                .map(|l| (l.name().to_string(), singletons[l.index()]))
                .collect(),
        };
        let rules = (0..TERMS)
            .flat_map(|a| (0..TERMS).map(move |b| (a, b)))
            .map(|(a, b)| FisRule {
                antecedents: vec![a as i32 + 1, b as i32 + 1],
                consequent: rules.0[a][b].index(),
                weight: 1.0,
                connective: Connective::And,
            })
            .collect();
        Self {
            name: "fgstsm_k1".to_string(),
            inputs: vec![input("s"), input("sdot")],
            output,
            rules,
            and_method: AndMethod::Prod,
            or_method: OrMethod::Probor,
            defuzzification: Defuzzification::WeightedAverage,
        }
    }

    /// Checks that the system can serve as the normalised K1 surface: exactly 2 inputs and every
    /// output constant a fraction in [0, 1].
    pub fn check_normalized_scheduler(&self, origin: &str) -> Result<(), FisError> {
        let err = |message: String| FisError {
            origin: origin.to_string(),
            line: None,
            message,
        };
        if self.inputs.len() != 2 {
            return Err(err(format!(
                "a K1 scheduler needs exactly 2 inputs (s/S, ṡ/D), this system has {}",
                self.inputs.len()
            )));
        }
        for (name, z) in &self.output.constants {
            if !(0.0..=1.0).contains(z) {
                return Err(err(format!(
                    "output constant '{name}' = {z}: a K1 scheduler's outputs are fractions of \
                     [k1-min, k1-max] and must lie in [0, 1]"
                )));
            }
        }
        Ok(())
    }

    /// Parses `.fis` text. `origin` (e.g. the file name) prefixes every error message.
    pub fn from_fis_str(text: &str, origin: &str) -> Result<Self, FisError> {
        Parser { origin }.parse(text)
    }

    /// Writes the system in MATLAB's `.fis` format (readable by `readfis` and by
    /// [`Self::from_fis_str`]).
    pub fn to_fis_string(&self) -> String {
        let mut out = String::new();
        self.write_fis(&mut out)
            .expect("writing to a String cannot fail");
        out
    }

    fn write_fis(&self, out: &mut String) -> fmt::Result {
        let and = match self.and_method {
            AndMethod::Prod => "prod",
            AndMethod::Min => "min",
        };
        let or = match self.or_method {
            OrMethod::Probor => "probor",
            OrMethod::Max => "max",
        };
        let defuzz = match self.defuzzification {
            Defuzzification::WeightedAverage => "wtaver",
            Defuzzification::WeightedSum => "wtsum",
        };
        writeln!(
            out,
            "[System]\nName='{}'\nType='sugeno'\nVersion=2.0",
            self.name
        )?;
        writeln!(
            out,
            "NumInputs={}\nNumOutputs=1\nNumRules={}",
            self.inputs.len(),
            self.rules.len()
        )?;
        writeln!(
            out,
            "AndMethod='{and}'\nOrMethod='{or}'\nImpMethod='prod'\nAggMethod='sum'"
        )?;
        writeln!(out, "DefuzzMethod='{defuzz}'")?;
        for (k, input) in self.inputs.iter().enumerate() {
            writeln!(out, "\n[Input{}]\nName='{}'", k + 1, input.name)?;
            writeln!(
                out,
                "Range=[{} {}]\nNumMFs={}",
                input.range[0],
                input.range[1],
                input.mfs.len()
            )?;
            for (j, (name, mf)) in input.mfs.iter().enumerate() {
                let (kind, params) = match *mf {
                    InputMembership::Piecewise(MembershipFunction::Triangle(t)) => {
                        ("trimf", vec![t.a, t.b, t.c])
                    }
                    InputMembership::Piecewise(MembershipFunction::Trapezoid(t)) => {
                        ("trapmf", vec![t.a, t.b, t.c, t.d])
                    }
                    InputMembership::Gaussian { sigma, centre } => ("gaussmf", vec![sigma, centre]),
                };
                let params: Vec<String> = params.iter().map(f64::to_string).collect();
                writeln!(
                    out,
                    "MF{}='{}':'{}',[{}]",
                    j + 1,
                    name,
                    kind,
                    params.join(" ")
                )?;
            }
        }
        let o = &self.output;
        writeln!(
            out,
            "\n[Output1]\nName='{}'\nRange=[{} {}]",
            o.name, o.range[0], o.range[1]
        )?;
        writeln!(out, "NumMFs={}", o.constants.len())?;
        for (j, (name, z)) in o.constants.iter().enumerate() {
            writeln!(out, "MF{}='{}':'constant',[{}]", j + 1, name, z)?;
        }
        writeln!(out, "\n[Rules]")?;
        for rule in &self.rules {
            let ante: Vec<String> = rule.antecedents.iter().map(i32::to_string).collect();
            let k = match rule.connective {
                Connective::And => 1,
                Connective::Or => 2,
            };
            writeln!(
                out,
                "{}, {} ({}) : {}",
                ante.join(" "),
                rule.consequent + 1,
                rule.weight,
                k
            )?;
        }
        Ok(())
    }
}

/// A `key=value` line of a section, with its line number.
struct Entry<'a> {
    line: usize,
    key: &'a str,
    value: &'a str,
}

/// A `[Header]` and the lines under it.
struct Section<'a> {
    name: &'a str,
    line: usize,
    entries: Vec<Entry<'a>>,
    /// Raw lines (for `[Rules]`).
    raw: Vec<(usize, &'a str)>,
}

struct Parser<'o> {
    origin: &'o str,
}

impl Parser<'_> {
    fn err<T>(&self, line: Option<usize>, message: impl Into<String>) -> Result<T, FisError> {
        Err(FisError {
            origin: self.origin.to_string(),
            line,
            message: message.into(),
        })
    }

    fn parse(&self, text: &str) -> Result<SugenoSystem, FisError> {
        let sections = self.split_sections(text)?;
        let find = |name: &str| sections.iter().find(|s| s.name.eq_ignore_ascii_case(name));
        for s in &sections {
            let known = s.name == "System"
                || s.name == "Rules"
                || s.name
                    .strip_prefix("Input")
                    .is_some_and(|k| k.parse::<usize>().is_ok())
                || s.name
                    .strip_prefix("Output")
                    .is_some_and(|k| k.parse::<usize>().is_ok());
            if !known {
                return self.err(Some(s.line), format!("unknown section [{}]", s.name));
            }
        }
        let Some(system) = find("System") else {
            return self.err(None, "missing [System] section");
        };
        let mut name = "fis".to_string();
        let (mut n_inputs, mut n_outputs, mut n_rules) = (None, None, None);
        let mut and_method = AndMethod::Prod;
        let mut or_method = OrMethod::Probor;
        let mut defuzzification = Defuzzification::WeightedAverage;
        let mut typed = false;
        for e in &system.entries {
            let l = Some(e.line);
            match e.key {
                "Name" => name = self.quoted(e)?.to_string(),
                "Type" => match self.quoted(e)? {
                    "sugeno" => typed = true,
                    other => {
                        return self.err(
                            l,
                            format!("Type='{other}' is not supported: only zero-order 'sugeno' systems are"),
                        );
                    }
                },
                "Version" => {}
                "NumInputs" => n_inputs = Some(self.count(e, MAX_INPUTS)?),
                // only 1 is supported; the bound just keeps the message short
                "NumOutputs" => n_outputs = Some(self.count(e, MAX_INPUTS)?),
                "NumRules" => n_rules = Some(self.count(e, MAX_RULES)?),
                "AndMethod" => {
                    and_method = match self.quoted(e)? {
                        "prod" => AndMethod::Prod,
                        "min" => AndMethod::Min,
                        other => {
                            return self.err(
                                l,
                                format!("AndMethod='{other}' is not supported (prod, min)"),
                            );
                        }
                    }
                }
                "OrMethod" => {
                    or_method = match self.quoted(e)? {
                        "probor" => OrMethod::Probor,
                        "max" => OrMethod::Max,
                        other => {
                            return self.err(
                                l,
                                format!("OrMethod='{other}' is not supported (probor, max)"),
                            );
                        }
                    }
                }
                "ImpMethod" => match self.quoted(e)? {
                    "prod" | "min" => {}
                    other => {
                        return self.err(
                            l,
                            format!("ImpMethod='{other}' is not supported (prod, min)"),
                        );
                    }
                },
                "AggMethod" => match self.quoted(e)? {
                    "sum" | "max" | "probor" => {}
                    other => {
                        return self.err(
                            l,
                            format!("AggMethod='{other}' is not supported (sum, max, probor)"),
                        );
                    }
                },
                "DefuzzMethod" => {
                    defuzzification = match self.quoted(e)? {
                        "wtaver" => Defuzzification::WeightedAverage,
                        "wtsum" => Defuzzification::WeightedSum,
                        other => {
                            return self.err(
                                l,
                                format!("DefuzzMethod='{other}' is not supported (wtaver, wtsum)"),
                            );
                        }
                    }
                }
                other => return self.err(l, format!("unsupported [System] key '{other}'")),
            }
        }
        if !typed {
            return self.err(Some(system.line), "[System] has no Type='sugeno'");
        }
        let Some(n_inputs) = n_inputs else {
            return self.err(Some(system.line), "[System] has no NumInputs");
        };
        if n_inputs == 0 {
            return self.err(Some(system.line), "NumInputs must be at least 1");
        }
        match n_outputs {
            Some(1) => {}
            Some(n) => {
                return self.err(
                    Some(system.line),
                    format!("NumOutputs={n}: only one output is supported"),
                );
            }
            None => return self.err(Some(system.line), "[System] has no NumOutputs"),
        }

        let mut inputs = Vec::with_capacity(n_inputs);
        for k in 1..=n_inputs {
            let Some(sec) = find(&format!("Input{k}")) else {
                return self.err(
                    None,
                    format!("NumInputs={n_inputs} but section [Input{k}] is missing"),
                );
            };
            inputs.push(self.input(sec)?);
        }
        if let Some(extra) = sections.iter().find(|s| {
            s.name
                .strip_prefix("Input")
                .and_then(|k| k.parse::<usize>().ok())
                > Some(n_inputs)
        }) {
            return self.err(
                Some(extra.line),
                format!("section [{}] beyond NumInputs={n_inputs}", extra.name),
            );
        }
        let Some(out_sec) = find("Output1") else {
            return self.err(None, "missing [Output1] section");
        };
        if let Some(extra) = sections
            .iter()
            .find(|s| s.name.starts_with("Output") && s.name != "Output1")
        {
            return self.err(
                Some(extra.line),
                format!("section [{}]: only one output is supported", extra.name),
            );
        }
        let output = self.output(out_sec)?;
        let Some(rules_sec) = find("Rules") else {
            return self.err(None, "missing [Rules] section");
        };
        if let Some(&(line, _)) = rules_sec.raw.get(MAX_RULES) {
            return self.err(
                Some(line),
                format!("[Rules] lists more than {MAX_RULES} rules (the limit)"),
            );
        }
        let mut rules = Vec::with_capacity(rules_sec.raw.len());
        for &(line, text) in &rules_sec.raw {
            rules.push(self.rule(line, text, &inputs, &output)?);
        }
        if let Some(n) = n_rules
            && n != rules.len()
        {
            return self.err(
                Some(rules_sec.line),
                format!("NumRules={n} but [Rules] lists {} rules", rules.len()),
            );
        }
        Ok(SugenoSystem {
            name,
            inputs,
            output,
            rules,
            and_method,
            or_method,
            defuzzification,
        })
    }

    fn split_sections<'a>(&self, text: &'a str) -> Result<Vec<Section<'a>>, FisError> {
        let mut sections: Vec<Section<'a>> = Vec::new();
        for (idx, raw) in text.lines().enumerate() {
            let line = idx + 1;
            let t = raw.trim().trim_start_matches('\u{feff}');
            if t.is_empty() || t.starts_with('%') || t.starts_with('#') {
                continue;
            }
            if let Some(rest) = t.strip_prefix('[') {
                let Some(name) = rest.strip_suffix(']') else {
                    return self.err(Some(line), format!("malformed section header '{t}'"));
                };
                if sections.iter().any(|s| s.name == name) {
                    return self.err(Some(line), format!("section [{name}] appears twice"));
                }
                sections.push(Section {
                    name,
                    line,
                    entries: Vec::new(),
                    raw: Vec::new(),
                });
                continue;
            }
            let Some(sec) = sections.last_mut() else {
                return self.err(Some(line), "text before the first [Section]");
            };
            if sec.name == "Rules" {
                sec.raw.push((line, t));
            } else if let Some((key, value)) = t.split_once('=') {
                let key = key.trim();
                if sec.entries.iter().any(|e| e.key == key) {
                    return self.err(
                        Some(line),
                        format!("key '{key}' appears twice in [{}]", sec.name),
                    );
                }
                sec.entries.push(Entry {
                    line,
                    key,
                    value: value.trim(),
                });
            } else {
                return self.err(Some(line), format!("expected key=value, found '{t}'"));
            }
        }
        Ok(sections)
    }

    fn quoted<'a>(&self, e: &Entry<'a>) -> Result<&'a str, FisError> {
        match e
            .value
            .strip_prefix('\'')
            .and_then(|v| v.strip_suffix('\''))
        {
            Some(v) => Ok(v),
            None => self.err(
                Some(e.line),
                format!(
                    "{}: expected a quoted string like '…', found {}",
                    e.key, e.value
                ),
            ),
        }
    }

    /// A count `0…max`, checked before anything is sized by it.
    fn count(&self, e: &Entry<'_>, max: usize) -> Result<usize, FisError> {
        let too_large = || {
            self.err(
                Some(e.line),
                format!("{}={} exceeds the limit {max}", e.key, e.value),
            )
        };
        match e.value.parse::<usize>() {
            Ok(n) if n <= max => Ok(n),
            Ok(_) => too_large(),
            Err(_) if !e.value.is_empty() && e.value.bytes().all(|b| b.is_ascii_digit()) => {
                too_large()
            }
            Err(_) => self.err(
                Some(e.line),
                format!("{}: expected a count, found {}", e.key, e.value),
            ),
        }
    }

    fn numbers(&self, line: usize, text: &str) -> Result<Vec<f64>, FisError> {
        let Some(inner) = text
            .trim()
            .strip_prefix('[')
            .and_then(|v| v.strip_suffix(']'))
        else {
            return self.err(
                Some(line),
                format!("expected a bracketed number list like [0 1], found {text}"),
            );
        };
        let mut out = Vec::new();
        for tok in inner
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty())
        {
            if out.len() == MAX_PARAMS {
                return self.err(
                    Some(line),
                    format!("more than {MAX_PARAMS} numbers in {text} (the limit)"),
                );
            }
            match tok.parse::<f64>() {
                Ok(v) if v.is_finite() => out.push(v),
                _ => return self.err(Some(line), format!("'{tok}' is not a finite number")),
            }
        }
        Ok(out)
    }

    fn range(&self, e: &Entry<'_>) -> Result<[f64; 2], FisError> {
        match self.numbers(e.line, e.value)?.as_slice() {
            &[lo, hi] if lo < hi => Ok([lo, hi]),
            _ => self.err(
                Some(e.line),
                format!("Range must be [lo hi] with lo < hi, found {}", e.value),
            ),
        }
    }

    /// Parses `'name':'type',[params]`.
    fn mf<'a>(&self, e: &Entry<'a>) -> Result<(&'a str, &'a str, Vec<f64>), FisError> {
        let bad = || {
            self.err(
                Some(e.line),
                format!("expected 'name':'type',[params], found {}", e.value),
            )
        };
        let Some((name, rest)) = e.value.split_once("':'") else {
            return bad();
        };
        let Some(name) = name.strip_prefix('\'') else {
            return bad();
        };
        let Some((kind, params)) = rest.split_once("',") else {
            return bad();
        };
        Ok((name, kind, self.numbers(e.line, params)?))
    }

    /// Reads `Name`, `Range`, `NumMFs` and returns them with the `MFj` entries in order.
    fn variable<'a, 's>(
        &self,
        sec: &'s Section<'a>,
    ) -> Result<(String, [f64; 2], Vec<&'s Entry<'a>>), FisError> {
        let (mut name, mut range, mut n_mfs) = (None, None, None);
        let mut mfs: Vec<(usize, &Entry<'a>)> = Vec::new();
        for e in &sec.entries {
            match e.key {
                "Name" => name = Some(self.quoted(e)?.to_string()),
                "Range" => range = Some(self.range(e)?),
                "NumMFs" => n_mfs = Some(self.count(e, MAX_MFS)?),
                k => match k.strip_prefix("MF").and_then(|j| j.parse::<usize>().ok()) {
                    Some(j) if j >= 1 => mfs.push((j, e)),
                    _ => {
                        return self.err(
                            Some(e.line),
                            format!("unsupported [{}] key '{k}'", sec.name),
                        );
                    }
                },
            }
        }
        let at = Some(sec.line);
        let Some(name) = name else {
            return self.err(at, format!("[{}] has no Name", sec.name));
        };
        let Some(range) = range else {
            return self.err(at, format!("[{}] has no Range", sec.name));
        };
        let Some(n_mfs) = n_mfs else {
            return self.err(at, format!("[{}] has no NumMFs", sec.name));
        };
        mfs.sort_by_key(|&(j, _)| j);
        if mfs.len() != n_mfs || mfs.iter().enumerate().any(|(k, &(j, _))| j != k + 1) {
            return self.err(
                at,
                format!(
                    "[{}]: NumMFs={n_mfs} but MF1…MF{n_mfs} are not all present once",
                    sec.name
                ),
            );
        }
        Ok((name, range, mfs.into_iter().map(|(_, e)| e).collect()))
    }

    fn input(&self, sec: &Section<'_>) -> Result<FisInput, FisError> {
        let (name, range, entries) = self.variable(sec)?;
        let mut mfs = Vec::with_capacity(entries.len());
        for e in entries {
            let (mf_name, kind, p) = self.mf(e)?;
            let l = Some(e.line);
            let mf = match (kind, p.as_slice()) {
                ("trimf", &[a, b, c]) if a <= b && b <= c => {
                    InputMembership::Piecewise(MembershipFunction::Triangle(Triangle { a, b, c }))
                }
                ("trimf", _) => return self.err(l, "trimf needs [a b c] with a ≤ b ≤ c"),
                ("trapmf", &[a, b, c, d]) if a <= b && b <= c && c <= d => {
                    InputMembership::Piecewise(MembershipFunction::Trapezoid(Trapezoid {
                        a,
                        b,
                        c,
                        d,
                    }))
                }
                ("trapmf", _) => return self.err(l, "trapmf needs [a b c d] with a ≤ b ≤ c ≤ d"),
                ("gaussmf", &[sigma, centre]) if sigma > 0.0 => {
                    InputMembership::Gaussian { sigma, centre }
                }
                ("gaussmf", _) => return self.err(l, "gaussmf needs [sigma c] with sigma > 0"),
                (other, _) => {
                    return self.err(
                        l,
                        format!("input membership function type '{other}' is not supported (trimf, trapmf, gaussmf)"),
                    );
                }
            };
            mfs.push((mf_name.to_string(), mf));
        }
        Ok(FisInput { name, range, mfs })
    }

    fn output(&self, sec: &Section<'_>) -> Result<FisOutput, FisError> {
        let (name, range, entries) = self.variable(sec)?;
        let mut constants = Vec::with_capacity(entries.len());
        for e in entries {
            let (mf_name, kind, p) = self.mf(e)?;
            match (kind, p.as_slice()) {
                ("constant", &[z]) => constants.push((mf_name.to_string(), z)),
                ("constant", _) => {
                    return self.err(Some(e.line), "constant output needs exactly one value [z]");
                }
                ("linear", _) => {
                    return self.err(
                        Some(e.line),
                        "output type 'linear' (first-order Sugeno) is not supported: only zero-order \
                         'constant' outputs are",
                    );
                }
                (other, _) => {
                    return self.err(
                        Some(e.line),
                        format!("output type '{other}' is not supported (constant)"),
                    );
                }
            }
        }
        Ok(FisOutput {
            name,
            range,
            constants,
        })
    }

    fn rule(
        &self,
        line: usize,
        text: &str,
        inputs: &[FisInput],
        output: &FisOutput,
    ) -> Result<FisRule, FisError> {
        let l = Some(line);
        let bad = || {
            self.err(
                l,
                format!("expected a rule like '1 2, 3 (1) : 1', found '{text}'"),
            )
        };
        let Some((body, conn)) = text.rsplit_once(':') else {
            return bad();
        };
        let connective = match conn.trim() {
            "1" => Connective::And,
            "2" => Connective::Or,
            other => {
                return self.err(
                    l,
                    format!("rule connective must be 1 (AND) or 2 (OR), found '{other}'"),
                );
            }
        };
        let Some((ante, rest)) = body.split_once(',') else {
            return bad();
        };
        let Some((cons, weight)) = rest.split_once('(') else {
            return bad();
        };
        let Some(weight) = weight.trim().strip_suffix(')') else {
            return bad();
        };
        let weight: f64 = match weight.trim().parse() {
            Ok(w) if (0.0..=1.0).contains(&w) => w,
            _ => {
                return self.err(
                    l,
                    format!("rule weight must be in [0, 1], found '{}'", weight.trim()),
                );
            }
        };
        let mut antecedents = Vec::with_capacity(inputs.len());
        for tok in ante.split_whitespace() {
            let Ok(a) = tok.parse::<i32>() else {
                return bad();
            };
            antecedents.push(a);
        }
        if antecedents.len() != inputs.len() {
            return self.err(
                l,
                format!(
                    "rule has {} antecedents but the system has {} inputs",
                    antecedents.len(),
                    inputs.len()
                ),
            );
        }
        for (j, &a) in antecedents.iter().enumerate() {
            if a.unsigned_abs() as usize > inputs[j].mfs.len() {
                return self.err(
                    l,
                    format!(
                        "input {} has {} membership functions, rule uses {a}",
                        j + 1,
                        inputs[j].mfs.len()
                    ),
                );
            }
        }
        if antecedents.iter().all(|&a| a == 0) {
            return self.err(l, "rule has no antecedent (all inputs are 'don't care')");
        }
        let consequent = match cons.trim().parse::<i64>() {
            Ok(c) if c >= 1 && (c as usize) <= output.constants.len() => c as usize - 1,
            _ => {
                return self.err(
                    l,
                    format!(
                        "rule consequent must be an output MF index 1…{}, found '{}' (0 and NOT are not supported)",
                        output.constants.len(),
                        cons.trim()
                    ),
                );
            }
        };
        Ok(FisRule {
            antecedents,
            consequent,
            weight,
            connective,
        })
    }
}
