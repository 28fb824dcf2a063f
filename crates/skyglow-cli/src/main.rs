//! `skyglow`: the command line of the skyglow renderer. It parses arguments into a validated job,
//! runs it through skyglow-core's public API, and presents the result.

mod bench;
mod cache;
mod colour;
mod dim;
mod eval;
mod far_sites;
mod interrupt;
mod labels;
mod ladder;
mod out;
mod plan;
mod plot;
mod render;
mod report;
mod scale;
mod scene_arg;
mod sites;
mod table;

use clap::Parser;
use skyglow_cli::args;

fn main() -> std::process::ExitCode {
    let cli = args::Cli::parse();
    interrupt::install();
    // The kernels many towns share are kept between runs in the user's cache directory.
    skyglow_core::fast::cache::KernelCache::user().install();
    let result = match cli.command {
        args::Command::Eval(a) => eval::run(a),
        args::Command::Render(a) => render::run(a),
        args::Command::Bench(a) => bench::run(a),
        args::Command::Plan(a) => plan::run(a),
        args::Command::Report(a) => report::run(a),
        args::Command::Dim(a) => dim::run(a),
        args::Command::Sites => sites::run(),
        args::Command::Cache(a) => cache::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        // The reader of stdout has gone (`skyglow plan | head`): it has what it wanted.
        Err(e) if out::is_broken_pipe(&e) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            out::say!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
