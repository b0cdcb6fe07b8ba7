//! Rewrite rules applied by the smart constructors of [`crate::expr::Arena`], as a small table.
//!
//! | rule | where |
//! |---|---|
//! | `c·R·sin²u + c·R·cos²u → c·R` | [`merge_pythagorean`], inside every sum |
//! | `sin(−x) → −sin x`, `cos(−x) → cos x` | `Arena::sin`, `Arena::cos` |
//! | `sin/cos` of a constant angle within 1e-10 of a multiple of π/2: exact `0`, `±1` | `Arena::sin`, `Arena::cos` |
//! | `x · (1/x) → 1` | `Arena::mul` |
//! | like terms collected, constants folded exactly | `Arena::add`, `Arena::mul` |

use super::arena::{Arena, Id, Node};
use super::number::Number;

/// Merges pairs of terms `c·R·sin²u` and `c·R·cos²u` of a sum (given as `(rest, coefficient)`
/// pairs sorted by `rest`, each `rest` once) into
/// `c·R`, repeatedly. Only looks nodes up (never creates a partner that does not exist).
pub fn merge_pythagorean(arena: &mut Arena, terms: &mut Vec<(Id, Number)>, constant: &mut Number) {
    loop {
        let mut found: Option<(Id, Id, Vec<Id>, Number)> = None;
        let find = |terms: &[(Id, Number)], id: Id| terms.binary_search_by_key(&id, |&(r, _)| r);
        for &(base, c) in terms.iter() {
            let Node::Mul(factors) = arena.node(base) else {
                continue;
            };
            for (i, &f) in factors.iter().enumerate() {
                let Node::Sin(u) = *arena.node(f) else {
                    continue;
                };
                if i + 1 >= factors.len() || factors[i + 1] != f {
                    continue;
                }
                let Some(cos_u) = arena.lookup(&Node::Cos(u)) else {
                    continue;
                };
                let mut rest: Vec<Id> = factors.to_vec();
                rest.drain(i..i + 2);
                let mut partner = rest.clone();
                partner.push(cos_u);
                partner.push(cos_u);
                partner.sort();
                let Some(pid) = arena.lookup(&Node::Mul(partner.into())) else {
                    continue;
                };
                if find(terms, pid).is_ok_and(|k| terms[k].1 == c) {
                    found = Some((base, pid, rest, c));
                    break;
                }
            }
            if found.is_some() {
                break;
            }
        }
        let Some((a, b, rest, c)) = found else { return };
        for id in [a, b] {
            if let Ok(k) = find(terms, id) {
                terms.remove(k);
            }
        }
        if rest.is_empty() {
            *constant = constant.add(c);
        } else {
            let r = arena.mul(rest);
            let (rc, rrest) = arena.split_coef(r);
            match rrest {
                None => *constant = constant.add(c.mul(rc)),
                Some(rr) => match find(terms, rr) {
                    Ok(k) => {
                        terms[k].1 = terms[k].1.add(c.mul(rc));
                        if terms[k].1.is_zero() {
                            terms.remove(k);
                        }
                    }
                    Err(k) => {
                        let e = Number::zero().add(c.mul(rc));
                        if !e.is_zero() {
                            terms.insert(k, (rr, e));
                        }
                    }
                },
            }
        }
    }
}
