fn main() {
    let path = "models/cascade_tanks.hys";
    let src = std::fs::read_to_string(path).unwrap();
    let ast = dsl::parse(&src, path).ast.unwrap();
    let c = compiler::compile(&ast, &Default::default()).unwrap();
    let p = compiler::pwa::convert(&c.mld, &Default::default()).unwrap();
    let x = [
        0.5984812411081996,
        0.04073760735261715,
        0.42081020541798825,
        0.6478423688422084,
    ];
    let u = [6.97174337765397e-5, 1.0, 0.0, 1.0];
    let r = p.regions_at(&x, &u, 1e-9);
    for &i in &r {
        let reg = &p.regions[i];
        println!(
            "region {i}: {} z {:?} dim {}",
            p.mode_text(reg),
            reg.maps.as_ref().unwrap().aux(&x, &u),
            reg.dim
        );
    }
    // model meaning
    let ev = compiler::eval::Evaluator::new(&c.model).unwrap();
    let mut given = vec![0.0; c.model.vars.len()];
    for (v, var) in c.model.vars.iter().enumerate() {
        let s = c.mld.var_slots[v];
        match s.vec {
            compiler::mld::VecKind::X => given[v] = x[s.index],
            compiler::mld::VecKind::U => given[v] = u[s.index],
            _ => {}
        }
        let _ = var;
    }
    let e = ev.eval(&given);
    for (v, var) in c.model.vars.iter().enumerate() {
        let s = c.mld.var_slots[v];
        match s.vec {
            compiler::mld::VecKind::Z | compiler::mld::VecKind::D => {
                println!("{} = {}", var.name, e.values[v])
            }
            compiler::mld::VecKind::X => println!("{}+ = {}", var.name, e.next[v]),
            _ => {}
        }
    }
    print!("{}", compiler::export::text::to_text(&c.mld));
}
