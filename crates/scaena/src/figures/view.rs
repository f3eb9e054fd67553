//! A 2-D view of the stage (plan or side elevation): world metres to SVG
//! pixels at one scale on both axes, the axes with their ticks, and the
//! world box a view shows.

use super::text::{esc, tick};
use crate::scene::Scene;
use glam::DVec3;
use std::fmt::Write;

/// A 2-D view: maps world metres to SVG pixels inside a box.
pub(super) struct View {
    pub(super) x0: f64,
    pub(super) y0: f64,
    pub(super) w: f64,
    pub(super) h: f64,
    /// World range shown: (a_min, a_max) horizontally, (b_min, b_max) vertically.
    pub(super) a: (f64, f64),
    pub(super) b: (f64, f64),
    /// The horizontal world coordinate grows to the left (the plan, seen
    /// from above with the audience at the bottom, has +x to the left).
    pub(super) flip: bool,
}

impl View {
    pub(super) fn fit(
        x0: f64,
        y0: f64,
        w: f64,
        h: f64,
        a: (f64, f64),
        b: (f64, f64),
        flip: bool,
    ) -> View {
        // Equal scale on both axes, centred.
        let s = (w / (a.1 - a.0)).min(h / (b.1 - b.0));
        let (ca, cb) = ((a.0 + a.1) / 2.0, (b.0 + b.1) / 2.0);
        let (ha, hb) = (w / s / 2.0, h / s / 2.0);
        View {
            x0,
            y0,
            w,
            h,
            a: (ca - ha, ca + ha),
            b: (cb - hb, cb + hb),
            flip,
        }
    }
    pub(super) fn scale(&self) -> f64 {
        self.w / (self.a.1 - self.a.0)
    }
    pub(super) fn x(&self, a: f64) -> f64 {
        if self.flip {
            self.x0 + self.w - (a - self.a.0) * self.scale()
        } else {
            self.x0 + (a - self.a.0) * self.scale()
        }
    }
    pub(super) fn y(&self, b: f64) -> f64 {
        self.y0 + self.h - (b - self.b.0) * self.scale()
    }
}

pub(super) fn axis_ticks(svg: &mut String, v: &View, a_label: &str, b_label: &str, step: f64) {
    let _ = write!(
        svg,
        r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="#fbfbf8" stroke="#999"/>"##,
        v.x0, v.y0, v.w, v.h
    );
    let mut t = (v.a.0 / step).ceil() * step;
    while t <= v.a.1 + 1e-9 {
        let x = v.x(t);
        let _ = write!(
            svg,
            r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#e4e4e0"/><text class="tick-a" data-m="{}" x="{x:.1}" y="{:.1}" font-size="11" text-anchor="middle" fill="#444">{}</text>"##,
            v.y0,
            v.y0 + v.h,
            tick(t),
            v.y0 + v.h + 13.0,
            tick(t)
        );
        t += step;
    }
    let mut t = (v.b.0 / step).ceil() * step;
    while t <= v.b.1 + 1e-9 {
        let y = v.y(t);
        let _ = write!(
            svg,
            r##"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#e4e4e0"/><text x="{:.1}" y="{:.1}" font-size="11" text-anchor="end" fill="#444">{}</text>"##,
            v.x0,
            v.x0 + v.w,
            v.x0 - 4.0,
            y + 4.0,
            tick(t)
        );
        t += step;
    }
    let _ = write!(
        svg,
        r##"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle" fill="#222">{}</text>"##,
        v.x0 + v.w / 2.0,
        v.y0 + v.h + 28.0,
        esc(a_label)
    );
    let _ = write!(
        svg,
        r##"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle" fill="#222" transform="rotate(-90 {:.1} {:.1})">{}</text>"##,
        v.x0 - 26.0,
        v.y0 + v.h / 2.0,
        v.x0 - 26.0,
        v.y0 + v.h / 2.0,
        esc(b_label)
    );
}

/// Words at the two ends of a view's horizontal axis (and below it): where
/// the audience and the two sides of the stage are.
pub(super) fn side_marks(svg: &mut String, v: &View, left: &str, right: &str) {
    let y = v.y0 + v.h + 28.0;
    let _ = write!(
        svg,
        r##"<text class="side-left" x="{:.1}" y="{y:.1}" font-size="12" font-weight="bold" fill="#5a4a2a">{}</text><text class="side-right" x="{:.1}" y="{y:.1}" font-size="12" font-weight="bold" fill="#5a4a2a" text-anchor="end">{}</text>"##,
        v.x0,
        esc(left),
        v.x0 + v.w,
        esc(right)
    );
}

/// Which two world coordinates a view shows.
#[derive(Clone, Copy)]
pub(super) enum Projection {
    /// Plan, seen from above with the audience at the bottom: z up the page
    /// (towards the wall), x to the left (its view is flipped).
    Plan,
    /// Side elevation: z to the right (towards the wall), y up.
    Side,
}

impl Projection {
    pub(super) fn map(self, p: DVec3) -> (f64, f64) {
        match self {
            Projection::Plan => (p.x, p.z),
            Projection::Side => (p.z, p.y),
        }
    }
}

pub(super) fn bounds_of(scene: &Scene, pr: Projection) -> ((f64, f64), (f64, f64)) {
    let mut pts: Vec<(f64, f64)> = Vec::new();
    for s in &scene.surfaces {
        for (a, b) in [(-1.0, -1.0), (1.0, 1.0), (1.0, -1.0), (-1.0, 1.0)] {
            pts.push(pr.map(s.from_uv(a * s.width_m / 2.0, b * s.height_m / 2.0)));
        }
    }
    for o in &scene.occluders {
        for sh in &o.shapes {
            let (c, r) = crate::occluder::bounding_sphere(sh);
            pts.push(pr.map(c - DVec3::splat(r)));
            pts.push(pr.map(c + DVec3::splat(r)));
        }
    }
    if matches!(pr, Projection::Side) {
        pts.push((pts.first().map_or(0.0, |p| p.0), 0.0));
    }
    let bb = |pts: &[(f64, f64)]| {
        (
            pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min),
            pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max),
            pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min),
            pts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max),
        )
    };
    // Sources within 4 m of the stage widen the view; farther ones (a
    // follow-spot at the back of the hall) are drawn at its edge.
    let (a0, a1, b0, b1) = bb(&pts);
    for (_, s) in scene.enabled_sources() {
        let (a, b) = pr.map(s.position_m);
        if a > a0 - 4.0 && a < a1 + 4.0 && b > b0 - 4.0 && b < b1 + 4.0 {
            pts.push((a, b));
        }
    }
    let (a0, a1, b0, b1) = bb(&pts);
    ((a0 - 0.5, a1 + 0.5), (b0 - 0.5, b1 + 0.5))
}
