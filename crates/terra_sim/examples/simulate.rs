//! Simulate a scenario and write the log: `cargo run --release -p terra_sim
//! --example simulate -- beach 1 /tmp/beach-1` (the CLI's `terralearn
//! simulate` does the same with a progress bar).

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("beach", String::as_str);
    let seed: u64 = args.get(2).map_or(Ok(1), |s| s.parse())?;
    let out = args.get(3).map_or("/tmp/terra_sim-example", String::as_str);
    let mut scenario = terra_sim::Scenario::load(name)?;
    if let Some(d) = args.get(4) {
        scenario.drive.distance_m = d.parse()?;
    }
    let t0 = std::time::Instant::now();
    let sim = terra_sim::simulate(&scenario, seed)?;
    let t1 = t0.elapsed().as_secs_f64();
    sim.write(std::path::Path::new(out))?;
    println!(
        "simulated in {t1:.2} s, written in {:.2} s total",
        t0.elapsed().as_secs_f64()
    );
    println!("{}", sim.summary);
    Ok(())
}
