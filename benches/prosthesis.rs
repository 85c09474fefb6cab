//! The design map of `walkcycle prosthesis`: 400 designs (20 × 20 knee flexion and
//! extension damping of the Hale 1990 transfemoral preset), each a prosthetic swing
//! from toe-off to heel strike compared with the sound swing. Target ≤ 2 s on 2 cores.

use walkcycle::config::ModelConfig;
use walkcycle::requests::prosthesis::ProsthesisRequest;

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 3)]
fn design_map_400() {
    let mut req = ProsthesisRequest::new(ModelConfig::default(), "hale-1990-transfemoral");
    req.grid_per_param = 20;
    let problem = req.problem().unwrap();
    let sound = problem.sound_swing().unwrap();
    let map = problem.map(20, &sound, &|| {});
    assert_eq!(map.len(), 400);
    divan::black_box(map);
}
