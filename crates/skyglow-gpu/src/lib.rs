//! skyglow-gpu: the samplers of skyglow-core as WGSL compute shaders, run through wgpu.
