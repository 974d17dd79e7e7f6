//! One pixel's ray tree as an SVG diagram, like the lecture's figures: the
//! pixel at the top, one node per ray below it, each joined to the ray that
//! spawned it (the eye ray to the pixel) by an edge coloured by the ray's
//! kind, labelled with the ray's weight `T` and contribution. Children are
//! in the canonical order of [`RayTree::render_text`]: the diagram of the
//! two engines' trees is the same when they agree.
//!
//! Plain text XML, written by hand (no font or crate needed). Each node is a
//! `<circle class="node KIND">`, each edge a `<line class="edge KIND">`;
//! `KIND` is `primary`, `reflection`, `refraction` or `shadow`.

use super::RayTree;
use crate::frame::stats::RayKind;
use std::fmt::Write;

/// Horizontal and vertical spacing, margin, node radius (SVG user units).
const DX: f64 = 150.0;
const DY: f64 = 110.0;
const MARGIN: f64 = 60.0;
const R: f64 = 9.0;

/// The colour of a ray's kind, as 8-bit sRGB (also the overlay's lines).
pub fn kind_colour(kind: RayKind, blocked: bool) -> [u8; 3] {
    match (kind, blocked) {
        (RayKind::Primary, _) => [230, 180, 0],
        (RayKind::Reflection, _) => [0, 120, 255],
        (RayKind::Refraction, _) => [0, 190, 60],
        (RayKind::Shadow, false) => [255, 120, 0],
        (RayKind::Shadow, true) => [220, 0, 0],
    }
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

fn class(kind: RayKind) -> &'static str {
    match kind {
        RayKind::Primary => "primary",
        RayKind::Reflection => "reflection",
        RayKind::Refraction => "refraction",
        RayKind::Shadow => "shadow",
    }
}

/// `&`, `<`, `>` and `"` as XML entities.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

impl RayTree {
    /// The diagram of the tree of pixel `pixel`; `title` heads it.
    pub fn render_svg(&self, pixel: (u32, u32), title: &str) -> String {
        let n = self.nodes.len();
        let children = self.children();
        /* layout: leaves one column apart in depth-first order, a parent
        centred over its first and last child; one row per generation */
        let mut x = vec![0.0f64; n];
        let mut level = vec![0usize; n];
        let mut next_leaf = 0.0f64;
        // Post-order with an explicit stack (a deep tree must not overflow the call stack).
        let mut stack: Vec<(u32, bool)> = children[n].iter().rev().map(|&r| (r, false)).collect();
        while let Some((i, done)) = stack.pop() {
            let kids = &children[i as usize];
            if done || kids.is_empty() {
                x[i as usize] = match (kids.first(), kids.last()) {
                    (Some(&a), Some(&b)) => (x[a as usize] + x[b as usize]) / 2.0,
                    _ => {
                        next_leaf += 1.0;
                        next_leaf - 1.0
                    }
                };
                continue;
            }
            stack.push((i, true));
            for &c in kids.iter().rev() {
                level[c as usize] = level[i as usize] + 1;
                stack.push((c, false));
            }
        }
        let roots = &children[n];
        let root_x = match (roots.first(), roots.last()) {
            (Some(&a), Some(&b)) => (x[a as usize] + x[b as usize]) / 2.0,
            _ => 0.0,
        };
        let px = |col: f64| MARGIN + col * DX;
        let py = |lev: usize| MARGIN + 40.0 + (lev + 1) as f64 * DY;
        let width = px(next_leaf.max(1.0) - 1.0) + MARGIN + DX / 2.0;
        let height = py(level.iter().copied().max().unwrap_or(0)) + MARGIN + 20.0;

        let mut s = String::new();
        let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif" font-size="11">"#
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        let _ = writeln!(s, r#"<text x="{MARGIN}" y="24" font-size="14">{}</text>"#, esc(title));
        /* the legend */
        for (k, (kind, blocked, label)) in [
            (RayKind::Primary, false, "eye"),
            (RayKind::Reflection, false, "reflection"),
            (RayKind::Refraction, false, "refraction"),
            (RayKind::Shadow, false, "shadow (unblocked)"),
            (RayKind::Shadow, true, "shadow (blocked)"),
        ]
        .into_iter()
        .enumerate()
        {
            let lx = MARGIN + k as f64 * 120.0;
            let _ = writeln!(
                s,
                r#"<line class="legend" x1="{lx}" y1="42" x2="{}" y2="42" stroke="{}" stroke-width="3"/><text x="{}" y="46">{label}</text>"#,
                lx + 20.0,
                hex(kind_colour(kind, blocked)),
                lx + 24.0
            );
        }
        /* the pixel */
        let (rx, ry) = (px(root_x), py(0) - DY);
        let _ = writeln!(
            s,
            r##"<rect class="pixel" x="{}" y="{}" width="80" height="22" fill="#eeeeee" stroke="black"/><text x="{}" y="{}" text-anchor="middle">pixel ({}, {})</text>"##,
            rx - 40.0,
            ry - 11.0,
            rx,
            ry + 4.0,
            pixel.0,
            pixel.1
        );
        /* edges first, so nodes are drawn over them */
        for (i, node) in self.nodes.iter().enumerate() {
            let (x2, y2) = (px(x[i]), py(level[i]));
            let (x1, y1) = match node.parent {
                Some(p) => (px(x[p as usize]), py(level[p as usize])),
                None => (rx, ry + 11.0),
            };
            let blocked = node.kind == RayKind::Shadow && node.prim.is_some();
            let c = hex(kind_colour(node.kind, blocked));
            let dash = if node.kind == RayKind::Shadow { r#" stroke-dasharray="5,3""# } else { "" };
            let _ = writeln!(
                s,
                r#"<line class="edge {}" x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" stroke="{c}" stroke-width="2"{dash}/>"#,
                class(node.kind)
            );
            let (mx, my) = ((x1 + x2) / 2.0, (y1 + y2) / 2.0);
            let w = node.weight;
            let v = node.contribution;
            let _ = writeln!(
                s,
                r#"<text class="label" x="{:.1}" y="{:.1}" fill="{c}">T ({:.3}, {:.3}, {:.3})</text><text class="label" x="{:.1}" y="{:.1}" fill="{c}">+ ({:.2e}, {:.2e}, {:.2e})</text>"#,
                mx + 4.0,
                my - 2.0,
                w.x,
                w.y,
                w.z,
                mx + 4.0,
                my + 11.0,
                v.x,
                v.y,
                v.z
            );
        }
        for (i, node) in self.nodes.iter().enumerate() {
            let (cx, cy) = (px(x[i]), py(level[i]));
            let blocked = node.kind == RayKind::Shadow && node.prim.is_some();
            let what = match (node.kind, node.prim) {
                (RayKind::Shadow, Some(p)) => format!("light {} blocked by {p}", node.light.unwrap_or(0)),
                (RayKind::Shadow, None) => format!("light {} unblocked", node.light.unwrap_or(0)),
                (_, Some(p)) => format!("prim {p}, t = {:.4}", node.t),
                (_, None) => "sky".to_string(),
            };
            let fill = if node.prim.is_none() && node.kind != RayKind::Shadow { "#cce4ff" } else { "white" };
            let _ = writeln!(
                s,
                r#"<circle class="node {}" cx="{cx:.1}" cy="{cy:.1}" r="{R}" fill="{fill}" stroke="{}" stroke-width="2"><title>{} depth {}: {}</title></circle><text x="{cx:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
                class(node.kind),
                hex(kind_colour(node.kind, blocked)),
                node.kind.name(),
                node.depth,
                esc(&what),
                cy + R + 13.0,
                esc(&what)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}
