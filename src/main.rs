use sumo_gail::sumo::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let r = Simulation::open(&LaunchOptions::new(&args[1]));
    match r {
        Err(e) => println!("ERR: {e}"),
        Ok(mut s) => {
            println!("dt {}", s.step_length().unwrap());
            let lanes = s.lanes().unwrap();
            println!("{} lanes; {:?}", lanes.len(), lanes[0]);
            let mut v = Vec::new();
            for _ in 0..100 { s.step().unwrap(); }
            s.read_vehicles(&mut v).unwrap();
            println!("{} vehicles {:?}", v.len(), v.first());
            s.close().map_err(|e| e.1).unwrap();
            let r2 = Simulation::open(&LaunchOptions::new(&args[1]));
            println!("reopen ok: {}", r2.is_ok());
        }
    }
}
