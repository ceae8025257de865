//! Transfer functions written as expressions in `s` and named parameters, e.g.
//! `k/((s + a)*(s + b))` or `exp(-T*s)*k/(s/w + 1)`.
//!
//! Grammar: `+ - * / ^`, parentheses, numbers, identifiers, `exp(..)`; `s` is the
//! Laplace variable, `j` the imaginary unit, `pi` the constant. Expressions compile
//! to a small stack program evaluated in complex arithmetic; rational expressions also
//! expand to numerator/denominator polynomials for stability checks.

use lti::{Complex64, Poly, Rational};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A parse or compile error, with the character offset into the expression.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExprError {
    /// Offset (in characters) from the start of the expression.
    pub offset: usize,
    /// What was wrong.
    pub message: String,
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "at character {}: {}", self.offset + 1, self.message)
    }
}

impl std::error::Error for ExprError {}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(char),
    LParen,
    RParen,
}

fn lex(src: &str) -> Result<Vec<(Tok, usize)>, ExprError> {
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut k = i + 1;
                if k < chars.len() && (chars[k] == '+' || chars[k] == '-') {
                    k += 1;
                }
                if k < chars.len() && chars[k].is_ascii_digit() {
                    i = k;
                    while i < chars.len() && chars[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let text: String = chars[start..i].iter().collect();
            let v: f64 = text.parse().map_err(|_| ExprError {
                offset: start,
                message: format!("malformed number '{text}'"),
            })?;
            out.push((Tok::Num(v), start));
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            out.push((Tok::Ident(chars[start..i].iter().collect()), start));
        } else if "+-*/^".contains(c) {
            out.push((Tok::Op(c), i));
            i += 1;
        } else if c == '(' {
            out.push((Tok::LParen, i));
            i += 1;
        } else if c == ')' {
            out.push((Tok::RParen, i));
            i += 1;
        } else {
            return Err(ExprError {
                offset: i,
                message: format!("unexpected character '{c}'"),
            });
        }
    }
    Ok(out)
}

/// Expression tree.
#[derive(Clone, Debug, PartialEq)]
enum Node {
    Const(Complex64),
    Param(usize),
    S,
    Neg(Box<Node>),
    Bin(char, Box<Node>, Box<Node>),
    Exp(Box<Node>),
}

struct Parser<'a> {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    params: &'a [String],
    len: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }
    fn offset(&self) -> usize {
        self.toks.get(self.pos).map(|t| t.1).unwrap_or(self.len)
    }
    fn err<T>(&self, message: String) -> Result<T, ExprError> {
        Err(ExprError {
            offset: self.offset(),
            message,
        })
    }
    fn expr(&mut self) -> Result<Node, ExprError> {
        let mut lhs = self.term()?;
        while let Some(Tok::Op(c @ ('+' | '-'))) = self.peek().cloned() {
            self.pos += 1;
            let rhs = self.term()?;
            lhs = Node::Bin(c, Box::new(lhs), Box::new(rhs));
        }
        Ok(lhs)
    }
    fn term(&mut self) -> Result<Node, ExprError> {
        let mut lhs = self.unary()?;
        while let Some(Tok::Op(c @ ('*' | '/'))) = self.peek().cloned() {
            self.pos += 1;
            let rhs = self.unary()?;
            lhs = Node::Bin(c, Box::new(lhs), Box::new(rhs));
        }
        Ok(lhs)
    }
    fn unary(&mut self) -> Result<Node, ExprError> {
        match self.peek() {
            Some(Tok::Op('-')) => {
                self.pos += 1;
                Ok(Node::Neg(Box::new(self.unary()?)))
            }
            Some(Tok::Op('+')) => {
                self.pos += 1;
                self.unary()
            }
            _ => self.power(),
        }
    }
    fn power(&mut self) -> Result<Node, ExprError> {
        let base = self.atom()?;
        if let Some(Tok::Op('^')) = self.peek() {
            self.pos += 1;
            let exp = self.unary()?;
            return Ok(Node::Bin('^', Box::new(base), Box::new(exp)));
        }
        Ok(base)
    }
    fn atom(&mut self) -> Result<Node, ExprError> {
        let Some((tok, _)) = self.toks.get(self.pos).cloned() else {
            return self.err("expression ends where a value was expected".into());
        };
        match tok {
            Tok::Num(v) => {
                self.pos += 1;
                Ok(Node::Const(Complex64::new(v, 0.0)))
            }
            Tok::LParen => {
                self.pos += 1;
                let e = self.expr()?;
                match self.peek() {
                    Some(Tok::RParen) => {
                        self.pos += 1;
                        Ok(e)
                    }
                    _ => self.err("expected ')'".into()),
                }
            }
            Tok::Ident(name) => {
                self.pos += 1;
                match name.as_str() {
                    "s" => Ok(Node::S),
                    "j" => Ok(Node::Const(Complex64::new(0.0, 1.0))),
                    "pi" => Ok(Node::Const(Complex64::new(std::f64::consts::PI, 0.0))),
                    "exp" => {
                        if self.peek() != Some(&Tok::LParen) {
                            return self.err("expected '(' after exp".into());
                        }
                        let arg = self.atom()?;
                        Ok(Node::Exp(Box::new(arg)))
                    }
                    _ => match self.params.iter().position(|p| *p == name) {
                        Some(i) => Ok(Node::Param(i)),
                        None => {
                            self.pos -= 1;
                            self.err(format!(
                                "unknown name '{name}' (known: s, j, pi, exp{}{})",
                                if self.params.is_empty() { "" } else { ", " },
                                self.params.join(", ")
                            ))
                        }
                    },
                }
            }
            Tok::Op(c) => self.err(format!("unexpected operator '{c}'")),
            Tok::RParen => self.err("unexpected ')'".into()),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Const(Complex64),
    Param(usize),
    S,
    Neg,
    Add,
    Sub,
    Mul,
    Div,
    PowInt(i32),
    Pow,
    Exp,
}

/// Largest evaluation stack depth an expression may need.
const MAX_DEPTH: usize = 64;

/// A compiled expression in `s` and parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    source: String,
    params: Vec<String>,
    ops: Vec<Op>,
    tree: Node,
}

fn compile(node: &Node, ops: &mut Vec<Op>, depth: usize, max: &mut usize) {
    *max = (*max).max(depth + 1);
    match node {
        Node::Const(c) => ops.push(Op::Const(*c)),
        Node::Param(i) => ops.push(Op::Param(*i)),
        Node::S => ops.push(Op::S),
        Node::Neg(a) => {
            compile(a, ops, depth, max);
            ops.push(Op::Neg);
        }
        Node::Exp(a) => {
            compile(a, ops, depth, max);
            ops.push(Op::Exp);
        }
        Node::Bin('^', a, b) => {
            compile(a, ops, depth, max);
            if let Some(n) = const_int(b) {
                ops.push(Op::PowInt(n));
            } else {
                compile(b, ops, depth + 1, max);
                ops.push(Op::Pow);
            }
        }
        Node::Bin(c, a, b) => {
            compile(a, ops, depth, max);
            compile(b, ops, depth + 1, max);
            ops.push(match c {
                '+' => Op::Add,
                '-' => Op::Sub,
                '*' => Op::Mul,
                _ => Op::Div,
            });
        }
    }
}

fn const_int(n: &Node) -> Option<i32> {
    let v = match n {
        Node::Const(c) if c.im == 0.0 => c.re,
        Node::Neg(inner) => match inner.as_ref() {
            Node::Const(c) if c.im == 0.0 => -c.re,
            _ => return None,
        },
        _ => return None,
    };
    (v.fract() == 0.0 && v.abs() <= 64.0).then_some(v as i32)
}

impl Expr {
    /// Parses `source` with the given parameter names (in the order values will be passed).
    pub fn parse(source: &str, params: &[String]) -> Result<Self, ExprError> {
        let toks = lex(source)?;
        // Parsing, compiling and expanding recurse over the tree; a bounded token
        // count bounds its depth, so no input can overflow the stack.
        if toks.len() > MAX_TOKENS {
            return Err(ExprError {
                offset: 0,
                message: format!(
                    "the expression has {} tokens, more than {MAX_TOKENS}",
                    toks.len()
                ),
            });
        }
        let mut p = Parser {
            toks,
            pos: 0,
            params,
            len: source.chars().count(),
        };
        let tree = p.expr()?;
        if p.pos < p.toks.len() {
            return p.err("unexpected text after the end of the expression".into());
        }
        let mut ops = Vec::new();
        let mut depth = 0;
        compile(&tree, &mut ops, 0, &mut depth);
        if depth > MAX_DEPTH {
            return Err(ExprError {
                offset: 0,
                message: format!("expression nests too deeply ({depth} > {MAX_DEPTH})"),
            });
        }
        Ok(Expr {
            source: source.to_string(),
            params: params.to_vec(),
            ops,
            tree,
        })
    }

    /// The text it was parsed from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Parameter names, in value order.
    pub fn params(&self) -> &[String] {
        &self.params
    }

    /// Whether the expression mentions `s`.
    pub fn depends_on_s(&self) -> bool {
        self.ops.iter().any(|o| matches!(o, Op::S))
    }

    /// Value at `s` with parameter values `p` (missing values read as 0).
    pub fn eval(&self, p: &[f64], s: Complex64) -> Complex64 {
        let mut stack = [Complex64::new(0.0, 0.0); MAX_DEPTH];
        let mut top = 0usize;
        for op in &self.ops {
            match *op {
                Op::Const(c) => {
                    stack[top] = c;
                    top += 1;
                }
                Op::Param(i) => {
                    stack[top] = Complex64::new(p.get(i).copied().unwrap_or(0.0), 0.0);
                    top += 1;
                }
                Op::S => {
                    stack[top] = s;
                    top += 1;
                }
                Op::Neg => stack[top - 1] = -stack[top - 1],
                Op::Exp => stack[top - 1] = stack[top - 1].exp(),
                Op::PowInt(n) => stack[top - 1] = stack[top - 1].powi(n),
                Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Pow => {
                    let b = stack[top - 1];
                    let a = stack[top - 2];
                    top -= 1;
                    stack[top - 1] = match op {
                        Op::Add => a + b,
                        Op::Sub => a - b,
                        Op::Mul => a * b,
                        Op::Div => a / b,
                        _ => a.powc(b),
                    };
                }
            }
        }
        stack[0]
    }

    /// Expands to numerator/denominator polynomials at parameter values `p`, if the
    /// expression is rational in `s` (integer powers only, no `exp` of `s`, real coefficients).
    pub fn rational(&self, p: &[f64]) -> Result<Rational, String> {
        let r = rational(&self.tree, p)?;
        if r.num.0.iter().chain(r.den.0.iter()).any(|c| !c.is_finite()) {
            return Err("polynomial coefficients are not finite".into());
        }
        Ok(r)
    }
}

fn real_const(c: Complex64, what: &str) -> Result<f64, String> {
    if c.im != 0.0 {
        return Err(format!(
            "{what} has an imaginary part: not a real rational function"
        ));
    }
    Ok(c.re)
}

/// Most tokens an expression may have: far above any transfer function written by
/// hand, low enough that the recursion over its tree stays shallow.
pub const MAX_TOKENS: usize = 400;

/// Highest degree of a numerator or denominator: far above any loop the
/// workspace handles (order [`lti::MAX_ORDER`]), low enough that the products and
/// the root finding of a hostile expression (`((s^64)^64)^64`, or `s*s*...` over
/// megabytes) stay cheap.
pub const MAX_DEGREE: usize = 64;

/// [`rational_of`], refusing a result above [`MAX_DEGREE`]: every intermediate
/// result goes through here, so the work of each product stays bounded.
fn rational(node: &Node, p: &[f64]) -> Result<Rational, String> {
    let r = rational_of(node, p)?;
    let degree = stored_degree(&r);
    if degree > MAX_DEGREE {
        return Err(format!(
            "the expression has degree {degree} in s, more than {MAX_DEGREE}"
        ));
    }
    Ok(r)
}

/// The degree the coefficient vectors are stored with, zero leading
/// coefficients included (`0*s^60` keeps 61): what the products cost.
fn stored_degree(r: &Rational) -> usize {
    r.num.0.len().max(r.den.0.len()).saturating_sub(1)
}

fn rational_of(node: &Node, p: &[f64]) -> Result<Rational, String> {
    let one = || Poly(vec![1.0]);
    Ok(match node {
        Node::Const(c) => Rational {
            num: Poly(vec![real_const(*c, "a constant")?]),
            den: one(),
        },
        Node::Param(i) => Rational {
            num: Poly(vec![p.get(*i).copied().unwrap_or(0.0)]),
            den: one(),
        },
        Node::S => Rational {
            num: Poly(vec![0.0, 1.0]),
            den: one(),
        },
        Node::Neg(a) => {
            let r = rational(a, p)?;
            Rational {
                num: r.num.scaled(-1.0),
                den: r.den,
            }
        }
        Node::Exp(a) => {
            let r = rational(a, p)?;
            if r.num.degree() == 0 && r.den.degree() == 0 {
                let v = (r.num.0.first().copied().unwrap_or(0.0)
                    / r.den.0.first().copied().unwrap_or(1.0))
                .exp();
                Rational {
                    num: Poly(vec![v]),
                    den: one(),
                }
            } else {
                return Err("exp of an expression in s (a delay) is not rational".into());
            }
        }
        Node::Bin(op, a, b) => {
            let ra = rational(a, p)?;
            if *op == '^' {
                let n = match const_int(b) {
                    Some(n) => n,
                    None => {
                        let rb = rational(b, p)?;
                        if rb.num.degree() == 0
                            && rb.den.degree() == 0
                            && ra.num.degree() == 0
                            && ra.den.degree() == 0
                        {
                            let base = ra.num.0[0] / ra.den.0[0];
                            let e = rb.num.0[0] / rb.den.0[0];
                            return Ok(Rational {
                                num: Poly(vec![base.powf(e)]),
                                den: one(),
                            });
                        }
                        return Err("only integer constant powers of s are rational".into());
                    }
                };
                // Refused before multiplying: the power's degree is known, and the
                // products of a high power are what would cost.
                let degree = stored_degree(&ra).saturating_mul(n.unsigned_abs() as usize);
                if degree > MAX_DEGREE {
                    return Err(format!(
                        "the expression has degree {degree} in s, more than {MAX_DEGREE}"
                    ));
                }
                let (base_n, base_d) = if n >= 0 {
                    (ra.num, ra.den)
                } else {
                    (ra.den, ra.num)
                };
                let mut num = one();
                let mut den = one();
                for _ in 0..n.unsigned_abs() {
                    num = num.mul(&base_n);
                    den = den.mul(&base_d);
                }
                return Ok(Rational { num, den });
            }
            let rb = rational(b, p)?;
            match op {
                '+' | '-' => {
                    let sign = if *op == '+' { 1.0 } else { -1.0 };
                    if ra.den == rb.den {
                        Rational {
                            num: ra.num.add(&rb.num.scaled(sign)),
                            den: ra.den,
                        }
                    } else {
                        Rational {
                            num: ra.num.mul(&rb.den).add(&rb.num.mul(&ra.den).scaled(sign)),
                            den: ra.den.mul(&rb.den),
                        }
                    }
                }
                '*' => Rational {
                    num: ra.num.mul(&rb.num),
                    den: ra.den.mul(&rb.den),
                },
                _ => Rational {
                    num: ra.num.mul(&rb.den),
                    den: ra.den.mul(&rb.num),
                },
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn degree_is_bounded_so_hostile_expressions_stay_cheap() {
        let started = std::time::Instant::now();
        let long = vec!["s"; 150].join("*");
        // Zero leading coefficients count: `(0*s^60)^61` is degree 0 but its
        // products are long; and a power is refused before it multiplies.
        let zeros = "(0*s^60)^61";
        let nested_powers = "(s+(s+0*s^22+k)^61+k)^61";
        for source in [
            "((s^64)^64)^64",
            "(s+1)^64*(s+1)^64",
            long.as_str(),
            zeros,
            nested_powers,
        ] {
            let e = Expr::parse(source, &["k".to_string()]).unwrap();
            let err = e.rational(&[1.0]).unwrap_err();
            assert!(err.contains("degree"), "{source}: {err}");
        }
        // Deep trees are refused before anything recurses over them.
        let nested = format!("{}s{}", "(".repeat(100_000), ")".repeat(100_000));
        for source in [vec!["s"; 100_000].join("*"), nested] {
            let err = Expr::parse(&source, &[]).unwrap_err();
            assert!(err.message.contains("tokens"), "{}", err.message);
        }
        assert!(Expr::parse("(s+1)^64", &[]).unwrap().rational(&[]).is_ok());
        assert!(started.elapsed().as_secs_f64() < 5.0);
    }

    #[test]
    fn evaluates_like_direct_arithmetic() {
        let e = Expr::parse(
            "k/((s + a)*(s + b)) - 2^3 + -s^2/4",
            &names(&["k", "a", "b"]),
        )
        .unwrap();
        let s = Complex64::new(0.3, 1.7);
        let (k, a, b) = (2.0, 3.0, 5.0);
        let direct = k / ((s + a) * (s + b)) - 8.0 - s * s / 4.0;
        assert!((e.eval(&[k, a, b], s) - direct).norm() < 1e-14);
        let d = Expr::parse("exp(-0.1*s)*1e-1", &[]).unwrap();
        assert!((d.eval(&[], s) - (-0.1 * s).exp() * 0.1).norm() < 1e-15);
        let c = Expr::parse("2*j*pi", &[]).unwrap();
        assert!((c.eval(&[], s) - Complex64::new(0.0, 2.0 * std::f64::consts::PI)).norm() < 1e-15);
    }

    #[test]
    fn rational_expansion_matches_evaluation() {
        let e = Expr::parse(
            "k*(s^2/w3^2 + 2*z3*s/w3 + 1)/((s/w1 + 1)*(s + a)^2) + 1/s",
            &names(&["k", "w3", "z3", "w1", "a"]),
        )
        .unwrap();
        let p = [0.5, 75.0, 0.05, 33.0, 2.0];
        let r = e.rational(&p).unwrap();
        for w in [0.1, 1.0, 10.0, 300.0] {
            let s = Complex64::new(0.0, w);
            let v = r.num.eval(s) / r.den.eval(s);
            let d = e.eval(&p, s);
            assert!((v - d).norm() <= 1e-12 * d.norm(), "{v} {d}");
        }
        assert!(Expr::parse("exp(-s)", &[]).unwrap().rational(&[]).is_err());
        assert!(Expr::parse("s^0.5", &[]).unwrap().rational(&[]).is_err());
    }

    #[test]
    fn errors_point_at_the_problem() {
        let err = Expr::parse("k/(s + q)", &names(&["k"])).err().unwrap();
        assert_eq!(err.offset, 7);
        assert!(err.message.contains("unknown name 'q'"));
        let err = Expr::parse("(s + 1", &[]).err().unwrap();
        assert_eq!(err.offset, 6);
        assert!(err.message.contains("expected ')'"));
        let err = Expr::parse("s $ 1", &[]).err().unwrap();
        assert_eq!(
            (err.offset, err.message.as_str()),
            (2, "unexpected character '$'")
        );
        assert!(Expr::parse("s 1", &[]).is_err());
        assert!(Expr::parse("", &[]).is_err());
        assert!(Expr::parse("1..2", &[]).is_err());
    }
}
