//! skyglow-viewer: an egui desktop app to edit cities and look around the sky.
fn main() {}
