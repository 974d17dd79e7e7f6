//! Where the wavefront engine's time goes: seconds per stage, summed over
//! tiles and threads, and optionally a timeline of every stage of every tile
//! per worker thread, exported in the Chrome trace format (open it in
//! `chrome://tracing` or <https://ui.perfetto.dev>). The clock is read twice
//! per stage per tile, never per ray.

use serde::Serialize;
use std::time::Instant;

/// The labelled stages; the same labels name the timeline's events.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    Generate,
    IntersectPrimary,
    IntersectReflection,
    IntersectRefraction,
    Shade,
    Reorder,
    Shadow,
    Film,
}

impl Stage {
    pub fn label(self) -> &'static str {
        match self {
            Stage::Generate => "generate",
            Stage::IntersectPrimary => "intersect/primary",
            Stage::IntersectReflection => "intersect/reflection",
            Stage::IntersectRefraction => "intersect/refraction",
            Stage::Shade => "shade",
            Stage::Reorder => "reorder",
            Stage::Shadow => "shadow",
            Stage::Film => "film",
        }
    }
}

/// Seconds per stage, summed over every tile and thread.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct StageSeconds {
    pub generate: f64,
    pub intersect_primary: f64,
    pub intersect_reflection: f64,
    pub intersect_refraction: f64,
    pub shade: f64,
    pub reorder: f64,
    pub shadow: f64,
    pub film: f64,
}

impl StageSeconds {
    fn slot(&mut self, s: Stage) -> &mut f64 {
        match s {
            Stage::Generate => &mut self.generate,
            Stage::IntersectPrimary => &mut self.intersect_primary,
            Stage::IntersectReflection => &mut self.intersect_reflection,
            Stage::IntersectRefraction => &mut self.intersect_refraction,
            Stage::Shade => &mut self.shade,
            Stage::Reorder => &mut self.reorder,
            Stage::Shadow => &mut self.shadow,
            Stage::Film => &mut self.film,
        }
    }
    pub fn add(&mut self, o: &StageSeconds) {
        self.generate += o.generate;
        self.intersect_primary += o.intersect_primary;
        self.intersect_reflection += o.intersect_reflection;
        self.intersect_refraction += o.intersect_refraction;
        self.shade += o.shade;
        self.reorder += o.reorder;
        self.shadow += o.shadow;
        self.film += o.film;
    }
    pub fn total(&self) -> f64 {
        self.generate
            + self.intersect_primary
            + self.intersect_reflection
            + self.intersect_refraction
            + self.shade
            + self.reorder
            + self.shadow
            + self.film
    }
}

/// One stage of one tile on one thread.
#[derive(Clone, Debug, Serialize)]
pub struct TraceEvent {
    pub stage: &'static str,
    pub thread: usize,
    pub tile: u64,
    /// Microseconds since the render started.
    pub start_us: f64,
    pub dur_us: f64,
}

/// A worker's stage clock.
#[derive(Debug)]
pub struct Clock {
    pub epoch: Instant,
    pub seconds: StageSeconds,
    pub events: Option<Vec<TraceEvent>>,
    pub tile: u64,
}

impl Clock {
    pub fn new(epoch: Instant, trace: bool) -> Self {
        Clock { epoch, seconds: StageSeconds::default(), events: trace.then(Vec::new), tile: 0 }
    }
    /// Account the time since `start` to `stage`.
    #[inline]
    pub fn stop(&mut self, stage: Stage, start: Instant) {
        let now = Instant::now();
        let dur = now.duration_since(start).as_secs_f64();
        *self.seconds.slot(stage) += dur;
        if let Some(ev) = self.events.as_mut() {
            ev.push(TraceEvent {
                stage: stage.label(),
                thread: rayon::current_thread_index().unwrap_or(0),
                tile: self.tile,
                start_us: start.duration_since(self.epoch).as_secs_f64() * 1e6,
                dur_us: dur * 1e6,
            });
        }
    }
}

/// The events as a Chrome trace (`{"traceEvents": [...]}`, complete events, one row per thread).
pub fn chrome_trace(events: &[TraceEvent]) -> serde_json::Value {
    let ev: Vec<_> = events
        .iter()
        .map(|e| {
            serde_json::json!({
                "name": e.stage, "cat": "wavefront", "ph": "X",
                "ts": e.start_us, "dur": e.dur_us, "pid": 1, "tid": e.thread,
                "args": { "tile": e.tile }
            })
        })
        .collect();
    serde_json::json!({ "traceEvents": ev, "displayTimeUnit": "ms" })
}
