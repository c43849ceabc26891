//! The 5×5 rule table of the K1 scheduler and its output labels (docs/controllers.md §3).

use serde::{Deserialize, Serialize};

use super::membership::TERMS;

/// Output label of a rule: very small … very large gain. TOML: `"VS"`, `"S"`, `"ME"`, `"L"`,
/// `"VL"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum OutputLabel {
    /// Very small (default singleton k1_min).
    #[serde(rename = "VS")]
    VerySmall,
    /// Small (default k1_min + ¼ range).
    #[serde(rename = "S")]
    Small,
    /// Medium (default k1_min + ½ range).
    #[serde(rename = "ME")]
    Medium,
    /// Large (default k1_min + ¾ range).
    #[serde(rename = "L")]
    Large,
    /// Very large (default k1_max).
    #[serde(rename = "VL")]
    VeryLarge,
}

impl OutputLabel {
    /// All labels in increasing order.
    pub const ALL: [OutputLabel; TERMS] = [
        OutputLabel::VerySmall,
        OutputLabel::Small,
        OutputLabel::Medium,
        OutputLabel::Large,
        OutputLabel::VeryLarge,
    ];

    /// Position 0..=4 in [`Self::ALL`] (the index of its singleton).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The label's name as written in TOML and `.fis` files.
    pub fn name(self) -> &'static str {
        ["VS", "S", "ME", "L", "VL"][self.index()]
    }
}

/// Rule table `R[a][b]`: "IF s is term a AND ṡ is term b THEN k1 = `R[a][b]`" (rows: s, columns:
/// ṡ, both in the order NB, N, ZO, P, PB). TOML: five rows of five labels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct RuleTable(pub [[OutputLabel; TERMS]; TERMS]);

impl Default for RuleTable {
    /// The table of docs/controllers.md §3: small gain while approaching the surface (s·ṡ < 0), large while moving
    /// away (s·ṡ > 0), VS on the surface.
    fn default() -> Self {
        use OutputLabel::{Large as L, Medium as ME, Small as S, VeryLarge as VL, VerySmall as VS};
        RuleTable([
            [VL, VL, L, ME, S],
            [VL, L, ME, S, VS],
            [ME, S, VS, S, ME],
            [VS, S, ME, L, VL],
            [S, ME, L, VL, VL],
        ])
    }
}

impl RuleTable {
    /// Whether `R[a][b] = R[4−a][4−b]` for all a, b, which makes the surface point-symmetric:
    /// `F(−s, −ṡ) = F(s, ṡ)`.
    pub fn is_point_symmetric(&self) -> bool {
        (0..TERMS).all(|a| (0..TERMS).all(|b| self.0[a][b] == self.0[TERMS - 1 - a][TERMS - 1 - b]))
    }
}
