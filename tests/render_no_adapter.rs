//! Without any usable adapter the headless setup fails with an actionable message.
//! (Own test binary: it changes the process environment.)

use intertrack::render::{Headless, RenderError};

#[test]
fn missing_adapter_gives_install_hint() {
    // Metal does not exist on this platform: no adapter can be found.
    std::env::set_var("WGPU_BACKEND", "metal");
    match Headless::new() {
        Err(e @ RenderError::NoAdapter(_)) => {
            let msg = e.to_string();
            assert!(msg.starts_with("no GPU adapter found"), "{msg}");
            assert!(msg.contains("apt-get install mesa-vulkan-drivers"), "{msg}");
        }
        Err(e) => panic!("unexpected error: {e}"),
        Ok(h) if cfg!(target_vendor = "apple") => drop(h),
        Ok(h) => panic!("unexpected adapter {}", h.describe()),
    }
}
