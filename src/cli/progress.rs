//! The progress bar on stderr: elapsed time, ETA and live Mrays/s, fed by the
//! render's [`Control`] counters (touched once per row or tile).

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use wavetrace::render::Control;

pub struct Progress {
    stop: Arc<AtomicBool>,
    handle: Option<std::thread::JoinHandle<()>>,
}

impl Progress {
    /// A bar over `total` pixels, or nothing when `quiet` or stderr is not a terminal.
    pub fn start(control: Arc<Control>, total: u64, quiet: bool, label: &str) -> Progress {
        let stop = Arc::new(AtomicBool::new(false));
        if quiet || !std::io::stderr().is_terminal() {
            return Progress { stop, handle: None };
        }
        let bar = ProgressBar::new(total);
        bar.set_style(
            ProgressStyle::with_template("{prefix} [{elapsed_precise}] {bar:40} {percent:>3}% ETA {eta} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_prefix(label.to_string());
        let s = stop.clone();
        let handle = std::thread::spawn(move || {
            let t0 = Instant::now();
            while !s.load(Ordering::Relaxed) {
                let px = control.pixels_done.load(Ordering::Relaxed);
                let rays = control.rays_done.load(Ordering::Relaxed);
                bar.set_position(px);
                let secs = t0.elapsed().as_secs_f64().max(1e-9);
                bar.set_message(format!("{:.2} Mrays/s", rays as f64 / secs / 1e6));
                std::thread::sleep(Duration::from_millis(100));
            }
            bar.finish_and_clear();
        });
        Progress { stop, handle: Some(handle) }
    }

    pub fn finish(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}
