//! Every shader parses and validates with naga (no GPU needed), with each value of its override
//! constants; every WGSL function has a Rust twin of the same name in the file of `src/twin/` named
//! after its WGSL file, and says so.

use skyglow_gpu::layout::tag;
use skyglow_gpu::shader::{self, ShaderModuleSource};

fn parse_validate(m: &ShaderModuleSource) -> (naga::Module, naga::valid::ModuleInfo) {
    let module = naga::front::wgsl::parse_str(&m.source)
        .unwrap_or_else(|e| panic!("{}: {}", m.name, e.emit_to_string(&m.source)));
    // No capabilities at all: the shaders use f32 and u32 only, so they run on any adapter.
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{}: {}", m.name, e.emit_to_string(&m.source)));
    (module, info)
}

#[test]
fn every_shader_module_parses_and_validates_without_capabilities() {
    for m in shader::all_modules() {
        let (module, _) = parse_validate(&m);
        for entry in &m.entry_points {
            assert!(
                module
                    .entry_points
                    .iter()
                    .any(|e| e.name == *entry && e.stage == naga::ShaderStage::Compute),
                "{} has no compute entry point {entry}",
                m.name,
            );
        }
    }
}

#[test]
fn the_render_shader_validates_for_every_method_specialisation() {
    let m = shader::render_module();
    let (module, info) = parse_validate(&m);
    for kind in [tag::METHOD_UNIFORM, tag::METHOD_PAPER, tag::METHOD_FAST] {
        for nodes in [20, 8, 32] {
            let mut constants = naga::back::PipelineConstants::default();
            constants.insert(shader::METHOD_KIND_OVERRIDE.to_string(), f64::from(kind));
            for (name, value) in skyglow_gpu::layout::column_overrides(nodes) {
                constants.insert(name.to_string(), value);
            }
            for entry in &m.entry_points {
                let (specialised, _) = naga::back::pipeline_constants::process_overrides(
                    &module,
                    &info,
                    Some((naga::ShaderStage::Compute, entry)),
                    &constants,
                )
                .unwrap_or_else(|e| panic!("{entry} METHOD_KIND = {kind}, {nodes} nodes: {e}"));
                assert!(specialised.overrides.iter().all(|(_, o)| o.init.is_some()));
            }
        }
    }
}

#[test]
fn a_broken_shader_is_rejected_with_its_location() {
    // The validation above can fail: a type error in the library is caught and located.
    let mut m = shader::render_module();
    m.source = m.source.replace(
        "return line.closest_approach_km - line.miss_distance_km * cot_omega;",
        "return 1u;",
    );
    let failed = match naga::front::wgsl::parse_str(&m.source) {
        Err(_) => true,
        Ok(module) => naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .is_err(),
    };
    assert!(failed, "a function returning u32 for f32 must not validate");
}

/// Names of the functions defined in a WGSL text.
fn wgsl_functions(text: &str) -> Vec<(usize, String)> {
    text.lines()
        .enumerate()
        .filter_map(|(i, line)| {
            let rest = line.strip_prefix("fn ")?;
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            Some((i, name))
        })
        .collect()
}

/// Each WGSL library file's twin: `src/twin/<its name>.rs`.
const TWINS: [(&str, &str); 9] = [
    ("common.wgsl", include_str!("../src/twin/common.rs")),
    ("geometry.wgsl", include_str!("../src/twin/geometry.rs")),
    ("extinction.wgsl", include_str!("../src/twin/extinction.rs")),
    ("atmosphere.wgsl", include_str!("../src/twin/atmosphere.rs")),
    ("integrand.wgsl", include_str!("../src/twin/integrand.rs")),
    ("methods.wgsl", include_str!("../src/twin/methods.rs")),
    ("sky.wgsl", include_str!("../src/twin/sky.rs")),
    ("render.wgsl", include_str!("../src/twin/render.rs")),
    (
        "fast_tables.wgsl",
        include_str!("../src/twin/fast_tables.rs"),
    ),
];

#[test]
fn every_wgsl_function_has_a_rust_twin_of_the_same_name_and_points_to_it() {
    let harness = include_str!("../src/harness.rs");
    let mut checked = 0;
    for (file, text) in shader::library_files() {
        let lines: Vec<&str> = text.lines().collect();
        for (i, name) in wgsl_functions(text) {
            if [
                shader::RENDER_ITEMS_ENTRY,
                shader::RENDER_PIXELS_ENTRY,
                shader::LEAF_ENTRY,
            ]
            .contains(&name.as_str())
                || shader::FAST_TABLE_ENTRIES.contains(&name.as_str())
            {
                // Entry points: their twins are the host's tile loop and `render_pixel`.
                continue;
            }
            if name == "leaf_eval" {
                // The harness's dispatcher: its twin is harness::twin_leaf.
                assert!(harness.contains("pub fn twin_leaf("));
                continue;
            }
            let twin_file = format!("src/twin/{}.rs", file.trim_end_matches(".wgsl"));
            let twin = TWINS
                .iter()
                .find(|(f, _)| *f == file)
                .unwrap_or_else(|| {
                    panic!("{file}: fn {name} needs its twin file {twin_file} in TWINS")
                })
                .1;
            assert!(
                twin.contains(&format!("pub fn {name}(")),
                "{file}: fn {name} has no twin `pub fn {name}` in {twin_file}"
            );
            // The comment block above the function names its twin.
            let mut j = i;
            let mut comment = String::new();
            while j > 0 && lines[j - 1].trim_start().starts_with("//") {
                j -= 1;
                comment.push_str(lines[j]);
            }
            assert!(
                comment.contains("Twin of"),
                "{file}: fn {name} has no comment pointing to its twin"
            );
            checked += 1;
        }
    }
    assert!(
        checked > 40,
        "only {checked} functions found: the scan is broken"
    );
}

#[test]
fn the_prelude_carries_every_shared_constant_once() {
    let prelude = shader::prelude();
    for (name, _, _) in skyglow_gpu::layout::shader_constants() {
        assert_eq!(
            prelude.matches(&format!("const {name}:")).count(),
            1,
            "{name}"
        );
    }
    // The constants are only in the prelude: no shader file defines its own.
    for (file, text) in shader::library_files() {
        assert!(
            !text.lines().any(|l| l.starts_with("const ")),
            "{file} defines a constant outside the generated prelude"
        );
    }
}
