//! Real roots of low-degree polynomials on an interval, in `f64`.
//!
//! Isolation by derivatives: the roots of `p'` split `[lo, hi]` into pieces
//! on which `p` is monotonic, so each piece holds at most one root, found by
//! Newton's method safeguarded by bisection (it never leaves the bracket).
//! The derivative's roots are found the same way, recursively, down to a
//! linear polynomial. No closed-form cubic or quartic formula is used: they
//! lose digits exactly where a ray grazes a torus.

/// Up to four roots, ascending.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Roots {
    values: [f64; 4],
    len: usize,
}

impl Roots {
    fn push(&mut self, t: f64) {
        if self.len > 0 && self.values[self.len - 1] >= t {
            return; // a root found twice (at a piece boundary)
        }
        if self.len < self.values.len() {
            self.values[self.len] = t;
            self.len += 1;
        }
    }

    /// The roots, ascending.
    pub(crate) fn as_slice(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

/// `p(t)` by Horner's rule; coefficients ascending (`c[0] + c[1]·t + ...`).
#[inline]
pub(crate) fn evaluate(coefficients: &[f64], t: f64) -> f64 {
    coefficients.iter().rev().fold(0.0, |acc, &c| acc * t + c)
}

/// `(p(t), p'(t))` by Horner's rule.
#[inline]
fn evaluate_with_derivative(coefficients: &[f64], t: f64) -> (f64, f64) {
    let mut value = 0.0;
    let mut slope = 0.0;
    for &c in coefficients.iter().rev() {
        slope = slope * t + value;
        value = value * t + c;
    }
    (value, slope)
}

/// All real roots of the polynomial (degree at most 4, coefficients
/// ascending) in the closed interval `[lo, hi]`, ascending. Double roots
/// are reported where the polynomial is exactly zero at a critical point;
/// a tangency that rounding lifts off zero is (correctly, to working
/// precision) no crossing.
pub(crate) fn real_roots(coefficients: &[f64], lo: f64, hi: f64) -> Roots {
    let mut degree = coefficients.len().min(5);
    while degree > 0 && coefficients[degree - 1] == 0.0 {
        degree -= 1;
    }
    let c = &coefficients[..degree];
    let mut roots = Roots::default();
    if lo.is_nan() || hi.is_nan() || lo > hi || degree <= 1 {
        return roots; // empty interval, a constant, or the zero polynomial
    }
    if degree == 2 {
        let t = -c[0] / c[1];
        if t >= lo && t <= hi {
            roots.push(t);
        }
        return roots;
    }
    let mut derivative = [0.0; 4];
    for i in 1..degree {
        derivative[i - 1] = c[i] * i as f64;
    }
    let critical = real_roots(&derivative[..degree - 1], lo, hi);

    let mut a = lo;
    let mut fa = evaluate(c, a);
    if fa == 0.0 {
        roots.push(a);
    }
    for &b in critical.as_slice().iter().chain(std::iter::once(&hi)) {
        let fb = evaluate(c, b);
        if (fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0) {
            roots.push(bracketed_root(c, a, b, fa));
        }
        if fb == 0.0 {
            roots.push(b);
        }
        a = b;
        fa = fb;
    }
    roots
}

/// The one root of `p` in `(a, b)`, where `p(a)` and `p(b)` have opposite
/// signs (`fa = p(a)`): Newton's method, falling back to bisection whenever
/// a step would leave the current bracket.
fn bracketed_root(c: &[f64], a: f64, b: f64, fa: f64) -> f64 {
    // `negative` is where p < 0, `positive` where p > 0.
    let (mut negative, mut positive) = if fa < 0.0 { (a, b) } else { (b, a) };
    let mut t = 0.5 * (a + b);
    for _ in 0..100 {
        let (f, df) = evaluate_with_derivative(c, t);
        if f == 0.0 {
            return t;
        }
        if f < 0.0 {
            negative = t;
        } else {
            positive = t;
        }
        let (low, high) = if negative < positive {
            (negative, positive)
        } else {
            (positive, negative)
        };
        let newton = t - f / df;
        let next = if newton > low && newton < high {
            newton
        } else {
            0.5 * (low + high)
        };
        if next == t || next <= low || next >= high {
            return t;
        }
        t = next;
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_roots(roots: &[f64]) -> Vec<f64> {
        // Expand Π (t − r) into ascending coefficients.
        let mut c = vec![1.0];
        for &r in roots {
            let mut next = vec![0.0; c.len() + 1];
            for (i, &ci) in c.iter().enumerate() {
                next[i + 1] += ci;
                next[i] -= r * ci;
            }
            c = next;
        }
        c
    }

    #[test]
    fn finds_four_separated_roots_in_order() {
        let c = from_roots(&[-1.5, 0.25, 0.3, 2.0]);
        let roots = real_roots(&c, -10.0, 10.0);
        let expected = [-1.5, 0.25, 0.3, 2.0];
        assert_eq!(roots.as_slice().len(), 4, "{roots:?}");
        for (got, want) in roots.as_slice().iter().zip(expected) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }

    #[test]
    fn respects_the_interval_and_exact_double_roots() {
        let c = from_roots(&[1.0, 1.0, 3.0, 4.0]);
        let roots = real_roots(&c, 0.0, 3.5);
        assert_eq!(roots.as_slice(), &[1.0, 3.0]);
        // No real roots at all: t⁴ + 1.
        assert!(
            real_roots(&[1.0, 0.0, 0.0, 0.0, 1.0], -5.0, 5.0)
                .as_slice()
                .is_empty()
        );
        // Degenerate polynomials.
        assert!(real_roots(&[0.0; 5], -1.0, 1.0).as_slice().is_empty());
        assert_eq!(real_roots(&[-1.0, 2.0], 0.0, 1.0).as_slice(), &[0.5]);
        assert!(real_roots(&[-1.0, 2.0], 1.0, 0.0).as_slice().is_empty());
    }
}
