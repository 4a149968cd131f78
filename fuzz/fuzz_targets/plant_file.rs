//! Any text as a plant file: parsing and validation either refuse it with a
//! `FileError` or give a plant that the programs can build and evaluate
//! (plant-proc's model, one acceleration, the energy) without a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use models::Plant;
use wire::PlantFile;

fuzz_target!(|text: &str| {
    let Ok(file) = PlantFile::from_toml_str("fuzz.toml", text) else { return };
    let (n, m) = (file.dof(), file.inputs());
    assert_eq!(file.coordinates().len(), n);
    let Ok(plant) = Plant::try_from_file(&file) else { return };
    assert_eq!((plant.dof(), plant.inputs()), (n, m));
    let (q, qd, u) = (vec![0.1; n], vec![-0.2; n], vec![1.0; m]);
    let mut qdd = vec![0.0; n];
    plant.acceleration(&q, &qd, &u, &mut qdd);
    let _ = plant.energy(&q, &qd);
});
