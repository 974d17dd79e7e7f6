//! `bench --plot`: an SVG of Mrays/s per scene and engine (top) and, for
//! the wavefront engine, per ray kind from its traversal kernels' stage
//! timers (bottom), drawn with plotters' SVG backend.

use plotters::prelude::*;
use wavetrace::bench::record::{BenchRun, Record};

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// A short scene name for the axis: the file stem.
fn short(scene: &str) -> String {
    std::path::Path::new(scene).file_stem().and_then(|s| s.to_str()).unwrap_or(scene).to_string()
}

/// One bar group per scene, one bar per series; `value(series, record)`.
struct Bars {
    scenes: Vec<String>,
    series: Vec<String>,
    /// `values[scene][series]`, `None` where a series has no bar.
    values: Vec<Vec<Option<f64>>>,
}

fn draw_bars<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    bars: &Bars,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let n = bars.scenes.len().max(1) as f64;
    let top = bars.values.iter().flatten().flatten().copied().fold(0.0_f64, f64::max).max(1e-6) * 1.15;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5..n - 0.5, 0.0..top)
        .map_err(err)?;
    let names = bars.scenes.clone();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(names.len().max(1) * 2 + 1)
        .x_label_formatter(&|v: &f64| {
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
                names[i as usize].clone()
            } else {
                String::new()
            }
        })
        .y_desc("Mrays/s")
        .draw()
        .map_err(err)?;
    let k = bars.series.len().max(1) as f64;
    let w = 0.8 / k;
    for (j, name) in bars.series.iter().enumerate() {
        let colour = COLOURS[j % COLOURS.len()];
        let rects = bars.values.iter().enumerate().filter_map(|(i, row)| {
            row[j].map(|v| {
                let x0 = i as f64 - 0.4 + j as f64 * w;
                Rectangle::new([(x0, 0.0), (x0 + w * 0.95, v)], colour.filled())
            })
        });
        chart
            .draw_series(rects)
            .map_err(err)?
            .label(name.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], colour.filled()));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(err)?;
    Ok(())
}

fn scenes_of(run: &BenchRun) -> Vec<String> {
    let mut v: Vec<String> = Vec::new();
    for r in &run.records {
        if !v.contains(&r.scene) {
            v.push(r.scene.clone());
        }
    }
    v
}

/// Series per engine and thread count: each record's Mrays/s at its median time.
fn engine_bars(run: &BenchRun) -> Bars {
    let scenes = scenes_of(run);
    let label = |r: &Record| format!("{} {}t", r.engine, r.threads);
    let mut series: Vec<String> = Vec::new();
    for r in &run.records {
        if !series.contains(&label(r)) {
            series.push(label(r));
        }
    }
    let values = scenes
        .iter()
        .map(|s| {
            series
                .iter()
                .map(|l| run.records.iter().find(|r| &r.scene == s && &label(r) == l).map(|r| r.mrays_per_second))
                .collect()
        })
        .collect();
    Bars { scenes: scenes.iter().map(|s| short(s)).collect(), series, values }
}

/// Series per ray kind: the wavefront kernels at the largest thread count.
fn kind_bars(run: &BenchRun) -> Bars {
    let scenes = scenes_of(run);
    let kinds = ["primary", "reflection", "refraction", "shadow"];
    let values = scenes
        .iter()
        .map(|s| {
            let r = run
                .records
                .iter()
                .filter(|r| &r.scene == s && r.kernel_mrays_per_second.is_some())
                .max_by_key(|r| r.threads);
            kinds
                .iter()
                .map(|k| {
                    r.and_then(|r| r.kernel_mrays_per_second).map(|m| match *k {
                        "primary" => m.primary,
                        "reflection" => m.reflection,
                        "refraction" => m.refraction,
                        _ => m.shadow,
                    })
                })
                .collect()
        })
        .collect();
    Bars {
        scenes: scenes.iter().map(|s| short(s)).collect(),
        series: kinds.iter().map(|k| k.to_string()).collect(),
        values,
    }
}

/// The SVG document of a benchmark run.
pub fn bench_svg(run: &BenchRun) -> Result<String, String> {
    // plotters lays text out with a registered font, even in SVG.
    wavetrace::io::font::ensure_registered();
    let mut svg = String::new();
    {
        let width = (160 * scenes_of(run).len() as u32).clamp(640, 1600);
        let root = SVGBackend::with_string(&mut svg, (width, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (upper, lower) = root.split_vertically(380);
        draw_bars(&upper, "Mrays/s per scene and engine (median of the timed runs)", &engine_bars(run))?;
        draw_bars(&lower, "wavefront traversal kernels, Mrays/s per ray kind (warm-up run)", &kind_bars(run))?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
