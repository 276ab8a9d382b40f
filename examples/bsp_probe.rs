#[path = "../tests/bsp_support/mod.rs"]
mod bsp_support;
use phong_oracle::reference::bsp::{BuildOrder, Tree};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let which = a[1].as_str();
    let tris = match which {
        "para" => bsp_support::paraboloid(a[2].parse().unwrap(), a[3].parse().unwrap()),
        "ico" => bsp_support::icosphere(a[2].parse().unwrap()),
        _ => bsp_support::soup(a[2].parse().unwrap(), a[3].parse().unwrap(), 7),
    };
    let input = bsp_support::named(tris);
    for order in [BuildOrder::Textbook, BuildOrder::Heuristic] {
        let t0 = std::time::Instant::now();
        let t = Tree::build(&input, order);
        let t1 = std::time::Instant::now();
        if input.len() <= 6000 { let _ = Tree::build_naive(&input, order); }
        println!("naive {:.3}s", t1.elapsed().as_secs_f64());
        println!("{which} n={} {order:?}: {:.3}s frags {} depth {} splits {}", input.len(), t0.elapsed().as_secs_f64(), t.fragments().len(), t.depth(), t.splits());
    }
}
