fn main() {
    let path = std::env::args().nth(1).unwrap();
    let src = std::fs::read_to_string(&path).unwrap();
    let ast = dsl::parse(&src, &path).ast.unwrap();
    let c = compiler::compile(&ast, &Default::default()).unwrap();
    for (minimal, overlaps) in [(false, false), (true, false), (true, true)] {
        let t = std::time::Instant::now();
        let o = compiler::pwa::Options {
            minimal,
            overlaps,
            ..Default::default()
        };
        let p = compiler::pwa::convert(&c.mld, &o).unwrap();
        println!(
            "minimal {minimal} overlaps {overlaps}: {} regions {} nodes {} lps {:.2}s",
            p.regions.len(),
            p.nodes,
            p.lps,
            t.elapsed().as_secs_f64()
        );
    }
}
