//! `skyglow cache`: where the kernel cache is, its size, and --clear.

use anyhow::{Context, Result};
use skyglow_cli::args::CacheArgs;
use skyglow_core::fast::cache::KernelCache;

pub fn run(args: CacheArgs) -> Result<()> {
    let cache = KernelCache::current();
    let Some((dir, files, bytes)) = cache.disk_usage() else {
        crate::out::stdout(
            "the kernel cache is in memory only (SKYGLOW_CACHE_DIR=off, or no HOME)\n",
        )?;
        return Ok(());
    };
    let mut out = format!(
        "kernel cache: {} ({files} files of kernel rings and field records, {:.1} MB of at most {:.0} MB: SKYGLOW_CACHE_MAX_MB)\n",
        dir.display(),
        bytes as f64 / 1e6,
        cache.max_bytes() as f64 / 1e6
    );
    if args.clear {
        let removed = cache
            .clear_disk()
            .with_context(|| format!("clearing the kernel cache in {}", dir.display()))?;
        out.push_str(&format!("removed {removed} files\n"));
    }
    crate::out::stdout(&out)?;
    Ok(())
}
