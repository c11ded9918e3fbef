//! Running compiled formulas on a fixed-size stack, and the operators' arithmetic.

use super::{Bin, Expr, Instr, MAX_STACK, Un};

impl Expr {
    pub(super) fn run(&self, x: f64, b: f64, values: &[f64]) -> f64 {
        let mut st = [0.0f64; MAX_STACK];
        let mut n = 0usize;
        for ins in &self.code {
            match *ins {
                Instr::Const(v) => {
                    st[n] = v;
                    n += 1;
                }
                Instr::X => {
                    st[n] = x;
                    n += 1;
                }
                Instr::B => {
                    st[n] = b;
                    n += 1;
                }
                Instr::Var(k) => {
                    st[n] = if self.bound {
                        values.get(k as usize).copied().unwrap_or(f64::NAN)
                    } else {
                        f64::NAN
                    };
                    n += 1;
                }
                Instr::Un(u) => st[n - 1] = un(u, st[n - 1]),
                Instr::Bin(o) => {
                    n -= 1;
                    st[n - 1] = bin(o, st[n - 1], st[n]);
                }
            }
        }
        if n == 1 { st[0] } else { f64::NAN }
    }
}

fn truth(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

fn un(u: Un, a: f64) -> f64 {
    match u {
        Un::Not => truth(a == 0.0),
        Un::Neg => -a,
        Un::Pos => a,
        Un::Acos => a.acos(),
        Un::Asin => a.asin(),
        Un::Atan => a.atan(),
        Un::Ceil => a.ceil(),
        Un::Cos => a.cos(),
        Un::Cosh => a.cosh(),
        Un::Exp => a.exp(),
        Un::Abs => a.abs(),
        Un::Floor => a.floor(),
        Un::Log => a.ln(),
        Un::Log10 => a.log10(),
        // numpy rounds half to even
        Un::Round => a.round_ties_even(),
        Un::Sin => a.sin(),
        Un::Sinh => a.sinh(),
        Un::Sqrt => a.sqrt(),
        Un::Tan => a.tan(),
        Un::Tanh => a.tanh(),
        Un::Log1p => a.ln_1p(),
        Un::Acosh => a.acosh(),
        Un::Asinh => a.asinh(),
        Un::Atanh => a.atanh(),
    }
}

fn bin(o: Bin, a: f64, b: f64) -> f64 {
    match o {
        Bin::Pow => a.powf(b),
        Bin::Mul => a * b,
        Bin::Div => a / b,
        // numpy.remainder: result has the sign of the divisor
        Bin::Rem => {
            let r = a % b;
            if r != 0.0 && ((r < 0.0) != (b < 0.0)) {
                r + b
            } else {
                r
            }
        }
        Bin::Add => a + b,
        Bin::Sub => a - b,
        Bin::And => truth(a != 0.0 && b != 0.0),
        Bin::Or => truth(a != 0.0 || b != 0.0),
        Bin::Gt => truth(a > b),
        Bin::Ge => truth(a >= b || (a.is_nan() && b.is_nan())),
        Bin::Eq => truth(a == b || (a.is_nan() && b.is_nan())),
        Bin::Neq => truth(!(a == b || (a.is_nan() && b.is_nan()))),
        Bin::Le => truth(a <= b || (a.is_nan() && b.is_nan())),
        Bin::Lt => truth(a < b),
        // Python's builtin min/max keep the first argument unless the second compares less/greater
        Bin::Min => {
            if b < a {
                b
            } else {
                a
            }
        }
        Bin::Max => {
            if b > a {
                b
            } else {
                a
            }
        }
        Bin::Atan2 => a.atan2(b),
        Bin::Fmod => a % b,
    }
}
