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
    /// Run `f` as stage `stage`: the stage runner, which times it and labels
    /// it in the timeline.
    #[inline]
    pub fn run<R>(&mut self, stage: Stage, f: impl FnOnce() -> R) -> R {
        let start = Instant::now();
        let r = f();
        self.stop(stage, start);
        r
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
    let mut bytes = Vec::new();
    write_chrome_trace(events, &mut bytes).expect("writing to a Vec cannot fail");
    serde_json::from_slice(&bytes).expect("the trace is valid JSON")
}

/// [`chrome_trace`], written event by event to `out`: a trace of many small
/// tiles is large, and a JSON tree of it in memory is some 15 times larger.
pub fn write_chrome_trace(events: &[TraceEvent], out: &mut dyn std::io::Write) -> std::io::Result<()> {
    #[derive(Serialize)]
    struct Args {
        tile: u64,
    }
    #[derive(Serialize)]
    struct Event {
        name: &'static str,
        cat: &'static str,
        ph: &'static str,
        ts: f64,
        dur: f64,
        pid: u32,
        tid: usize,
        args: Args,
    }
    out.write_all(b"{\"traceEvents\": [")?;
    for (i, e) in events.iter().enumerate() {
        if i > 0 {
            out.write_all(b",\n")?;
        }
        let ev = Event {
            name: e.stage,
            cat: "wavefront",
            ph: "X",
            ts: e.start_us,
            dur: e.dur_us,
            pid: 1,
            tid: e.thread,
            args: Args { tile: e.tile },
        };
        serde_json::to_writer(&mut *out, &ev)?;
    }
    out.write_all(b"],\n\"displayTimeUnit\": \"ms\"}\n")
}

/// An upper bound on the events one tile records at `max_depth`: generate
/// and film, four stages of the primary wave, and at each further depth a
/// reorder and four stages for each of the reflection and refraction waves.
pub fn events_per_tile(max_depth: u32) -> u64 {
    2 + 4 + 9 * max_depth.saturating_sub(1) as u64
}
