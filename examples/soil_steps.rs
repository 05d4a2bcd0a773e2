//! A fixed piece of work for counting the soil step's instructions: `paper-d90` (FREE joint)
//! on brick-like fBm (H 0.36, σ 8 mm, 256² on 1 m, seed 1) over the `gravel` preset, 1,000
//! steps settling and 2,000 driving. Wall-clock benchmarks on a shared machine move by ±15%, so
//! changes to the soil path are measured with
//!
//! ```text
//! cargo build --release --example soil_steps
//! valgrind --tool=callgrind --toggle-collect='rover_opt::sim::dynamics::step*' \
//!     target/release/examples/soil_steps
//! ```
//!
//! It prints the final state (position, wheel spins, the first wheel's per-disk tyre
//! deflections) so that a change meant to be bit-identical can be checked to be so.

use nalgebra::Vector3;
use rover_opt::rover::{Joint, Preset};
use rover_opt::sim::{RoverModel, Scratch, State, step};
use rover_opt::terrain::{Band, FbmParams, GridSpec, Ground, Soil, generate};

fn main() {
    let brick = FbmParams::new(0.36, 0.008, Band::ALL).expect("a valid fBm");
    let grid = GridSpec::new(256, 256, 1.0, 1.0).expect("a valid grid");
    let map = generate(&brick, &grid, 1);
    let terrain = Ground::new(&map).with_soil(Soil::preset("gravel"));
    let (d, p) = Preset::PaperD90.build(Joint::Free);
    let model = RoverModel::new(&d, &p);
    let z =
        map.height(0.2, 0.5) + d.wheel_diameter / 2.0 + d.gear_offset + p.body_height / 2.0 + 0.01;
    let mut state = State::at_rest(Vector3::new(0.2, 0.5, z), 0.0);
    let mut scratch = Scratch::default();
    for (steps, throttle) in [(1000, 0.0), (2000, 3.0)] {
        for _ in 0..steps {
            step(&model, &terrain, &mut state, throttle, &mut scratch).expect("a finite step");
        }
    }
    println!("position {:?}", state.position);
    println!("spin {:?}", state.spin);
    println!(
        "tyre deflection, wheel 0 {:?}",
        &state.tyre_deflection[0][..p.disks_for(d.wheel_width)]
    );
}
