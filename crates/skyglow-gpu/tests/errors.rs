//! What goes wrong goes wrong as a typed error, never a panic or a silent black image: methods
//! without a GPU version, frames that make no sense, buffers larger than the adapter allows, a
//! lost device, an OpenGL device. Also the `--backend` library call.

mod common;

use common::{gpu, skipped};
use skyglow_core::job::Device;
use skyglow_core::render::{RenderError, never_cancelled, no_progress, render_frame};
use skyglow_core::{Camera, Method, RenderJob, Scene, Sky};
use skyglow_gpu::layout::UnsupportedMethod;
use skyglow_gpu::{
    Backend, Frame, GpuContext, GpuError, GpuRenderer, RendererOptions, TimingSource,
};

#[test]
fn the_reference_method_is_a_typed_error_on_the_gpu_and_runs_on_the_cpu_under_auto() {
    let reference = Method::from_name("reference").expect("reference");
    let job = RenderJob::new(Scene::default(), reference.clone(), Camera::AllSky, 8, 8);
    let auto = job
        .render(&Backend::Auto, &no_progress, &never_cancelled)
        .expect("auto falls back");
    assert_eq!(auto.placement.device, Device::Cpu);
    assert!(
        auto.placement.reason.starts_with("auto: "),
        "{}",
        auto.placement.describe()
    );
    let Some(ctx) = gpu() else { return };
    let mut r = GpuRenderer::new(ctx).expect("a renderer");
    let e = r
        .render_timed(&auto.sky, &Camera::AllSky, 8, 8, &reference)
        .expect_err("no GPU reference");
    assert_eq!(e, GpuError::UnsupportedMethod(UnsupportedMethod::Reference));
    let e = job
        .render(&Backend::Gpu, &no_progress, &never_cancelled)
        .err()
        .expect("no GPU reference");
    let unsupported = GpuError::UnsupportedMethod(UnsupportedMethod::Reference).to_string();
    assert_eq!(e, RenderError::Failed(unsupported));
}

#[test]
fn the_render_job_gives_the_same_image_on_both_backends() {
    let uniform = Method::from_name("uniform").expect("uniform");
    let job = RenderJob::new(Scene::default(), uniform.clone(), Camera::AllSky, 12, 12);
    let cpu = job
        .render(&Backend::Cpu, &no_progress, &never_cancelled)
        .expect("cpu");
    assert_eq!(cpu.placement.device, Device::Cpu);
    assert_eq!(
        cpu.rendered,
        render_frame(cpu.sky.clone(), &uniform, &job.frame, &no_progress)
    );
    let Some(ctx) = gpu() else { return };
    let done = std::sync::atomic::AtomicUsize::new(0);
    let progress = |d: usize, n: usize| {
        assert!(d <= n);
        done.store(d, std::sync::atomic::Ordering::Relaxed);
    };
    let on_gpu = job
        .render(&Backend::Gpu, &progress, &never_cancelled)
        .expect("gpu");
    assert_eq!(done.into_inner(), 12, "progress reaches the last row");
    assert!(matches!(on_gpu.placement.device, Device::Gpu(_)));
    assert_eq!(on_gpu.rendered.image.in_sky, cpu.rendered.image.in_sky);
    let stats = skyglow_core::render::compare::compare_images(
        &on_gpu.rendered.image,
        &cpu.rendered.image,
        1e-6,
    );
    assert!(stats.max < 1e-3, "{}", stats.describe());
    let (_, timing) = GpuRenderer::new(ctx)
        .expect("a renderer")
        .render_timed(&cpu.sky, &Camera::AllSky, 12, 12, &uniform)
        .expect("a timed GPU render");
    assert!(timing.gpu_seconds > 0.0);
    if timing.adapter.timestamp_queries {
        assert_eq!(timing.source, TimingSource::GpuTimestamps);
    }
    if timing.adapter.is_software {
        assert!(
            timing.adapter.label().contains("software"),
            "{}",
            timing.adapter.label()
        );
    }
    assert_eq!(Backend::from_name("auto"), Some(Backend::Auto));
    assert_eq!(Backend::from_name("vulkan"), None);
}

#[test]
fn frames_that_make_no_sense_are_errors() {
    let Some(ctx) = gpu() else { return };
    let sky = Sky::prepare(
        &Scene::default(),
        &skyglow_core::RenderPlan::for_scene(&Scene::default()),
    );
    let fast = Method::from_name("fast").expect("fast");
    let mut r = GpuRenderer::new(ctx).expect("a renderer");
    let frame = Frame::whole(Camera::AllSky, 8, 8);
    assert_eq!(
        r.render_frame(&frame, &|_, _| {}, &|| false)
            .expect_err("not prepared"),
        GpuError::NotPrepared
    );
    assert!(matches!(
        r.render_timed(&sky, &Camera::AllSky, 0, 8, &fast),
        Err(GpuError::InvalidFrame(_))
    ));
    r.prepare(&sky, &fast).expect("prepares");
    let outside = Frame {
        x0: 5,
        width: 4,
        ..frame
    };
    assert!(matches!(
        r.render_frame(&outside, &|_, _| {}, &|| false),
        Err(GpuError::InvalidFrame(_))
    ));
    // A cancelled frame is `None`, not an image.
    assert!(
        r.render_frame(&frame, &|_, _| {}, &|| true)
            .expect("no error")
            .is_none()
    );
}

#[test]
fn buffers_beyond_the_adapters_binding_limit_are_typed_errors() {
    let Some(ctx) = gpu() else { return };
    let sky = Sky::prepare(
        &skyglow_gpu::scenes::hard_scene(),
        &skyglow_core::RenderPlan::for_scene(&skyglow_gpu::scenes::hard_scene()),
    );
    let uniform = skyglow_gpu::scenes::hard_method("uniform").expect("uniform");
    // An adapter that allowed 256 bytes per binding cannot hold the four cities (320 bytes); one
    // that allowed 512 holds them, but not the 63 items of one pixel (1008 bytes).
    let tiny = |bytes| {
        GpuRenderer::with_options(
            ctx,
            RendererOptions {
                max_tile_bytes: Some(bytes),
                ..RendererOptions::default()
            },
        )
        .expect("a renderer")
    };
    let e = tiny(256)
        .render_timed(&sky, &Camera::AllSky, 4, 4, &uniform)
        .expect_err("too large");
    assert!(matches!(e, GpuError::BufferTooLarge { .. }), "{e}");
    let mut r = tiny(512);
    let e = r
        .render_timed(&sky, &Camera::AllSky, 4, 4, &uniform)
        .expect_err("too large");
    assert!(
        matches!(&e, GpuError::BufferTooLarge { what, .. } if what.contains("line integrals")),
        "{e}"
    );
    // The real limit: a frame too wide for 32-bit pixel indices is refused before anything is
    // allocated.
    let mut r = GpuRenderer::new(ctx).expect("a renderer");
    let huge = r.render_timed(&sky, &Camera::AllSky, 1 << 17, 1 << 16, &uniform);
    assert!(matches!(huge, Err(GpuError::InvalidFrame(_))), "{huge:?}");
}

#[test]
fn a_lost_device_is_an_error_not_a_panic() {
    let Some(_) = gpu() else { return };
    // A device of its own, so that losing it harms no other test.
    let ctx = GpuContext::new().expect("a second device");
    let sky = Sky::prepare(
        &Scene::default(),
        &skyglow_core::RenderPlan::for_scene(&Scene::default()),
    );
    let fast = Method::from_name("fast").expect("fast");
    let mut r = GpuRenderer::new(&ctx).expect("a renderer");
    r.render_timed(&sky, &Camera::AllSky, 4, 4, &fast)
        .expect("renders before");
    ctx.device().destroy();
    let e = r
        .render_timed(&sky, &Camera::AllSky, 4, 4, &fast)
        .expect_err("the device is gone");
    assert!(
        matches!(
            e,
            GpuError::DeviceLost { .. } | GpuError::Wgpu { .. } | GpuError::Poll(_)
        ),
        "{e}"
    );
    eprintln!("after destroy: {e}");
}

/// wgpu's GL backend is refused for compute, however the device came: Mesa's GL gave wrong images
/// (docs/gpu-backends.md). Runs wherever wgpu finds a GL adapter (Mesa's llvmpipe on Linux, with
/// or without Vulkan), and skips loudly elsewhere.
#[test]
fn an_opengl_device_is_refused_for_compute() {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::GL,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    });
    let Ok(adapter) = pollster::block_on(instance.request_adapter(&Default::default())) else {
        skipped(
            "no OpenGL adapter to refuse",
            "wgpu's GL backend found none",
        );
        return;
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_limits: adapter.limits(),
        ..Default::default()
    }))
    .expect("a GL device");
    let name = adapter.get_info().name;
    let e = GpuContext::from_parts(adapter, device, queue).expect_err("GL is refused");
    let GpuError::GlComputeNotTrusted { adapter: label } = &e else {
        panic!("not the GL refusal: {e}");
    };
    assert!(label.contains(&name) && label.contains("[Gl"), "{label}");
    let text = e.to_string();
    assert!(
        text.contains("GL compute is not trusted") && text.contains("--backend cpu"),
        "{text}"
    );
}
