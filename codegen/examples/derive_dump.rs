//! Development aid: prints the grouped parameters, coefficient sets and M(q) of a model.
fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "models/planar_2r_elastic.toml".into());
    let robot = match robodyn_codegen::model::load(std::path::Path::new(&path)) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let t = std::time::Instant::now();
    let d = match robodyn_codegen::derivation::Derivation::new(&robot) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    eprintln!("derived in {:?}, {} nodes", t.elapsed(), d.arena.len());
    let names = robot.coordinate_names();
    let syms = robot.symbols.clone();
    let gn = d.grouped.names.clone();
    let namer = |v: robodyn_codegen::expr::Var| -> String {
        use robodyn_codegen::expr::Var::*;
        match v {
            Param(i) => syms[i as usize].name.clone(),
            Q(i) => names[i as usize].clone(),
            Qd(i) => format!("d{}", names[i as usize]),
            Qdd(i) => format!("dd{}", names[i as usize]),
            Coef(i) => gn[i as usize].clone(),
            Input(i) => format!("u{i}"),
            Base(i) => format!("base{i}"),
        }
    };
    use robodyn_codegen::expr::print::{Style, render};
    println!("grouped:");
    for (n, v) in d.grouped.names.iter().zip(&d.grouped.values) {
        println!("  {n} = {}", render(&d.arena, *v, Style::Text, &namer));
    }
    for (label, set) in [("inertial", &d.inertial), ("dynamic", &d.dynamic)] {
        println!("{label} p = {} gap {:?}", set.len(), set.basis.gap);
        for (n, v) in set.names.iter().zip(&set.values) {
            println!("  {n} = {}", render(&d.arena, *v, Style::Text, &namer));
        }
    }
    if robot.dof() <= 4 {
        for (i, row) in d.mass_matrix.iter().enumerate() {
            for (j, e) in row.iter().enumerate() {
                if j >= i {
                    let mut ar = d.arena.clone();
                    let p = robodyn_codegen::expr::poly::expand(&mut ar, *e, 10000)
                        .map(|p| robodyn_codegen::expr::poly::to_expr(&mut ar, &p))
                        .unwrap_or(*e);
                    println!(
                        "M{}{} = {}",
                        i + 1,
                        j + 1,
                        render(&ar, p, Style::Text, &namer)
                    );
                }
            }
        }
    }
}
