//! Loads a scenario (default: the built-in case study) and prints its initial configuration.
use ambidex::scenario::Scenario;
fn main() {
    let s = match std::env::args().nth(1) {
        Some(p) => Scenario::from_path(std::path::Path::new(&p)),
        None => Scenario::paper(),
    };
    match s {
        Ok(s) => {
            println!("q = {:?}", s.initial_state.q.as_slice());
            println!("eta = {:?}", s.initial_state.eta);
            println!("dl = {:?}", s.initial_state.delta_l);
        }
        Err(e) => println!("error: {e}"),
    }
}
