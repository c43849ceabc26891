//! Small sparse polynomials over DAG atoms, reduced modulo cos²q + sin²q = 1.
//!
//! Every node of the expression graph may carry the expansion of its value as a polynomial in
//! "atoms" (input variables, or nodes whose own expansion grew beyond [`TERM_LIMIT`] terms). The
//! graph uses it to see identities that its structural canonicalisation cannot: rotations that
//! undo each other (c·(c x − s y) + s·(s x + c y) = x), c²a + s²b = a + s²(b − a), and equal values
//! built along different paths. Cosine powers are reduced, c_j² → 1 − s_j², so the form is
//! canonical for polynomials in sin and cos of the same angle.

use std::collections::BTreeMap;

use crate::coefficients::Numbers;

/// Largest number of terms a node's expansion may have before the node becomes an atom.
pub const TERM_LIMIT: usize = 24;

/// Terms whose coefficient cancels to within this fraction of the largest contribution are
/// dropped (the residue of rounding, not of the value).
const CANCELLATION: f64 = 1e-13;

/// A monomial: (atom id, exponent) sorted by atom id, exponents ≥ 1.
pub type Monomial = Vec<(u32, u8)>;

/// A polynomial: monomials in increasing order with non-zero coefficients.
#[derive(Clone, Debug, PartialEq)]
pub struct Poly {
    /// (monomial, coefficient), sorted by monomial.
    pub terms: Vec<(Monomial, f64)>,
}

/// Hashable key of a polynomial (coefficients by bit pattern).
pub type PolyKey = Vec<(Monomial, u64)>;

impl Poly {
    /// The constant `c`.
    pub fn constant(c: f64) -> Poly {
        if c == 0.0 {
            Poly { terms: vec![] }
        } else {
            Poly {
                terms: vec![(vec![], c)],
            }
        }
    }

    /// The atom `id` to the first power.
    pub fn atom(id: u32) -> Poly {
        Poly {
            terms: vec![(vec![(id, 1)], 1.0)],
        }
    }

    /// The hash key.
    pub fn key(&self) -> PolyKey {
        self.terms
            .iter()
            .map(|(m, c)| (m.clone(), c.to_bits()))
            .collect()
    }

    /// −p (`numbers` does the coefficient arithmetic).
    pub fn neg(&self, numbers: Numbers<'_>) -> Poly {
        Poly {
            terms: self
                .terms
                .iter()
                .map(|(m, c)| (m.clone(), numbers.neg(*c)))
                .collect(),
        }
    }

    /// p + q.
    pub fn add(
        &self,
        other: &Poly,
        sin_of_cos: &impl Fn(u32) -> Option<u32>,
        numbers: Numbers<'_>,
    ) -> Poly {
        let mut acc = Accumulator::new(numbers);
        for (m, c) in self.terms.iter().chain(&other.terms) {
            acc.push(m.clone(), *c);
        }
        acc.finish(sin_of_cos)
    }

    /// p · q.
    pub fn mul(
        &self,
        other: &Poly,
        sin_of_cos: &impl Fn(u32) -> Option<u32>,
        numbers: Numbers<'_>,
    ) -> Poly {
        let mut acc = Accumulator::new(numbers);
        for (ma, ca) in &self.terms {
            for (mb, cb) in &other.terms {
                acc.push(multiply_monomials(ma, mb), numbers.mul(*ca, *cb));
            }
        }
        acc.finish(sin_of_cos)
    }

    /// If p = k·atom, returns (k, atom).
    pub fn as_scaled_atom(&self) -> Option<(f64, u32)> {
        match self.terms.as_slice() {
            [(m, c)] if m.len() == 1 && m[0].1 == 1 => Some((*c, m[0].0)),
            _ => None,
        }
    }

    /// If p is constant, its value.
    pub fn as_constant(&self) -> Option<f64> {
        match self.terms.as_slice() {
            [] => Some(0.0),
            [(m, c)] if m.is_empty() => Some(*c),
            _ => None,
        }
    }
}

fn multiply_monomials(a: &Monomial, b: &Monomial) -> Monomial {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].0.cmp(&b[j].0) {
            std::cmp::Ordering::Less => {
                out.push(a[i]);
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                out.push(b[j]);
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                out.push((a[i].0, a[i].1.saturating_add(b[j].1)));
                i += 1;
                j += 1;
            }
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    out
}

/// Sums terms, reduces cos² → 1 − sin², and drops cancelled terms.
struct Accumulator<'a> {
    terms: BTreeMap<Monomial, (f64, f64)>,
    numbers: Numbers<'a>,
}

impl<'a> Accumulator<'a> {
    fn new(numbers: Numbers<'a>) -> Accumulator<'a> {
        Accumulator {
            terms: BTreeMap::new(),
            numbers,
        }
    }

    fn push(&mut self, m: Monomial, c: f64) {
        let numbers = self.numbers;
        let e = self.terms.entry(m).or_insert((0.0, 0.0));
        e.0 = numbers.add(e.0, c);
        e.1 = e.1.max(c.abs());
    }

    fn finish(mut self, sin_of_cos: &impl Fn(u32) -> Option<u32>) -> Poly {
        // reduce until no cosine appears squared
        loop {
            let pending: Vec<Monomial> = self
                .terms
                .keys()
                .filter(|m| m.iter().any(|&(a, e)| e >= 2 && sin_of_cos(a).is_some()))
                .cloned()
                .collect();
            if pending.is_empty() {
                break;
            }
            for m in pending {
                let (c, scale) = self.terms.remove(&m).unwrap_or((0.0, 0.0));
                let k = m
                    .iter()
                    .position(|&(a, e)| e >= 2 && sin_of_cos(a).is_some())
                    .unwrap_or(0);
                let (cos_id, e) = m[k];
                let sin_id = sin_of_cos(cos_id).unwrap_or(cos_id);
                // m = rest · c^e = rest · c^(e−2) · (1 − s²)
                let mut rest = m.clone();
                if e == 2 {
                    rest.remove(k);
                } else {
                    rest[k].1 = e - 2;
                }
                let with_sin = multiply_monomials(&rest, &vec![(sin_id, 2)]);
                let numbers = self.numbers;
                let e1 = self.terms.entry(rest).or_insert((0.0, 0.0));
                e1.0 = numbers.add(e1.0, c);
                e1.1 = e1.1.max(scale);
                let e2 = self.terms.entry(with_sin).or_insert((0.0, 0.0));
                e2.0 = numbers.add(e2.0, numbers.neg(c));
                e2.1 = e2.1.max(scale);
            }
        }
        Poly {
            terms: self
                .terms
                .into_iter()
                .filter(|(_, (c, scale))| c.abs() > CANCELLATION * scale)
                .map(|(m, (c, _))| (m, c))
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // atoms: 0 = s, 1 = c, 2 = x, 3 = y
    fn sin_of_cos(a: u32) -> Option<u32> {
        (a == 1).then_some(0)
    }

    #[test]
    fn rotation_and_its_inverse_cancel() {
        let (s, c, x, y) = (Poly::atom(0), Poly::atom(1), Poly::atom(2), Poly::atom(3));
        let f = sin_of_cos;
        let n = Numbers(None);
        let cx_sy = c.mul(&x, &f, n).add(&s.mul(&y, &f, n).neg(n), &f, n);
        let sx_cy = s.mul(&x, &f, n).add(&c.mul(&y, &f, n), &f, n);
        let back = c.mul(&cx_sy, &f, n).add(&s.mul(&sx_cy, &f, n), &f, n);
        assert_eq!(back, x);
    }

    #[test]
    fn cosine_squared_is_reduced() {
        let (s, c) = (Poly::atom(0), Poly::atom(1));
        let f = sin_of_cos;
        let n = Numbers(None);
        let one = c.mul(&c, &f, n).add(&s.mul(&s, &f, n), &f, n);
        assert_eq!(one.as_constant(), Some(1.0));
    }
}
