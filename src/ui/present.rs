//! Presenting a frame on a thread of its own, so that the next frame's UI
//! is built while this one is still being rasterized.
//!
//! On a CPU adapter (lavapipe) `present` is where the frame's pixels are
//! waited for and copied to the window: 15–20 ms of a 1280×800 frame in
//! which the UI thread used to sit idle, while the rasterizer threads sat
//! idle during the UI's own work. With the present on this thread the two
//! overlap. Before the next frame acquires a surface texture (and before
//! the surface is configured or dropped) the UI thread waits for the
//! present in flight: a frame never overtakes the one before, and no
//! surface texture is acquired while another is still held.
//!
//! If the thread cannot be started, frames are presented inline as before;
//! so they are on macOS and iOS, where AppKit's layers belong to the main
//! thread (gfx-rs/wgpu#2727: a surface used from another thread there
//! shows nothing).

use std::sync::mpsc;
use std::thread::JoinHandle;

/// Presents surface textures on a background thread, one at a time.
pub struct Presenter {
    /// Frames to present; `None` when presenting inline.
    frames: Option<mpsc::Sender<wgpu::SurfaceTexture>>,
    /// One message per frame presented.
    presented: mpsc::Receiver<()>,
    /// Frames sent and not yet presented.
    in_flight: usize,
    thread: Option<JoinHandle<()>>,
}

impl Presenter {
    /// A presenter for `queue`'s surface textures.
    pub fn new(queue: &wgpu::Queue) -> Self {
        let (frames_tx, frames_rx) = mpsc::channel::<wgpu::SurfaceTexture>();
        let (presented_tx, presented) = mpsc::channel();
        let thread_queue = queue.clone();
        let on_thread = !cfg!(any(target_os = "macos", target_os = "ios"));
        let thread = on_thread
            .then(|| {
                std::thread::Builder::new()
                    .name("intertrack present".into())
                    .spawn(move || {
                        for frame in frames_rx {
                            thread_queue.present(frame);
                            if presented_tx.send(()).is_err() {
                                break;
                            }
                        }
                    })
                    .ok()
            })
            .flatten();
        Presenter {
            frames: thread.is_some().then_some(frames_tx),
            presented,
            in_flight: 0,
            thread,
        }
    }

    /// Presents `frame` (on the thread, or here when there is none).
    pub fn present(&mut self, queue: &wgpu::Queue, frame: wgpu::SurfaceTexture) {
        let frame = match &self.frames {
            Some(frames) => match frames.send(frame) {
                Ok(()) => {
                    self.in_flight += 1;
                    return;
                }
                // The thread is gone: present here from now on.
                Err(mpsc::SendError(frame)) => frame,
            },
            None => frame,
        };
        self.frames = None;
        queue.present(frame);
    }

    /// Waits until every frame sent has been presented.
    pub fn wait(&mut self) {
        while self.in_flight > 0 {
            if self.presented.recv().is_err() {
                // The thread ended (it panicked): nothing is in flight.
                self.frames = None;
                self.in_flight = 0;
                return;
            }
            self.in_flight -= 1;
        }
    }
}

impl Drop for Presenter {
    fn drop(&mut self) {
        self.wait();
        self.frames = None; // ends the thread's loop
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}
