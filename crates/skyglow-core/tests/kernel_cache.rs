//! The kernel cache (`kernel_cache`): a second field of the same kind of towns builds no ring and
//! gives the same sky, from memory and from disk; the same towns again evaluate nothing (the
//! field's record); any change to what a ring depends on (here K, the tolerance) builds new rings.
//! One test: the cache is the process's, shared by its tests.

use skyglow_core::fast::cache;
use skyglow_core::fast::field::TownField;
use skyglow_core::scene::CityPosition;
use skyglow_core::{Direction, Method, RenderPlan, Scene, Sky};
use skyglow_model::methods::FastParams;

fn field(scene: &Scene, tolerance: f64) -> TownField {
    let sky = Sky::prepare(scene, &RenderPlan::fixed(scene));
    let members = (0..scene.cities.len()).collect();
    TownField::build(
        &sky.cities,
        members,
        tolerance,
        &Method::Fast(FastParams { tolerance }),
    )
}

fn values(field: &TownField) -> Vec<u64> {
    [(0.0, 0.0), (45.0, 30.0), (80.0, 200.0), (89.0, 310.0)]
        .into_iter()
        .map(|(z, a)| field.value(Direction::from_degrees(z, a)).to_bits())
        .collect()
}

#[test]
fn the_kernel_cache_reuses_rings_only_for_the_same_kernel() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    cache::KernelCache::in_directory(dir.path()).install();
    let tolerance = 0.02;
    let scene = Scene::random_towns(120, 4);

    let first = field(&scene, tolerance);
    assert!(first.kernel_rings.built > 0 && first.kernel_rings.found == 0);
    let files = std::fs::read_dir(dir.path().join("kernels"))
        .expect("the cache's directory")
        .count();
    assert!(files > 0, "the rings are on disk");

    // Again in this process: every ring from memory, the same sky to the last bit.
    let again = field(&scene, tolerance);
    assert_eq!(again.kernel_rings.built, 0);
    assert_eq!(again.kernel_rings.found, first.kernel_rings.built);
    assert_eq!(values(&again), values(&first));
    // The same towns: the field's last round from its record, its check included.
    assert_eq!(again.build_evaluations, 0);
    assert_eq!(again.estimated_error, first.estimated_error);

    // As a new process would: from the disk.
    cache::clear_memory();
    let from_disk = field(&scene, tolerance);
    assert_eq!(from_disk.kernel_rings.built, 0);
    assert_eq!(values(&from_disk), values(&first));
    assert_eq!(from_disk.build_evaluations, 0);

    // One town moved inside the towns' range: the same rings.
    let mut moved = scene.clone();
    if let CityPosition::Local { east_km, .. } = &mut moved.cities[5].position {
        *east_km += 1.0;
    }
    // Its field is checked again (its record is another town's).
    let moved_field = field(&moved, tolerance);
    assert_eq!(moved_field.kernel_rings.built, 0);
    assert!(moved_field.build_evaluations > 0);

    // Another K is another kernel, and so is another tolerance.
    let mut hazy = scene.clone();
    hazy.atmosphere.k = 2.0;
    let hazy_field = field(&hazy, tolerance);
    assert!(hazy_field.kernel_rings.built > 0 && hazy_field.kernel_rings.found == 0);
    assert_ne!(values(&hazy_field), values(&first));
    let finer = field(&scene, 0.5 * tolerance);
    assert!(finer.kernel_rings.built > 0);

    // Memory only: nothing more on disk.
    cache::KernelCache::memory_only().install();
    cache::clear_memory();
    let before = std::fs::read_dir(dir.path().join("kernels"))
        .expect("the cache's directory")
        .count();
    let mut other = scene.clone();
    other.atmosphere.k = 3.0;
    assert!(field(&other, tolerance).kernel_rings.built > 0);
    let after = std::fs::read_dir(dir.path().join("kernels"))
        .expect("the cache's directory")
        .count();
    assert_eq!(before, after);
}
