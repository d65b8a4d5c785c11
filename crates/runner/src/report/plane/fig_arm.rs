//! `plane_arm`: the arm's deterministic motion at q* up to the contact (a
//! few poses and the mallet's path), the two discs at the contact, and the
//! puck's path from P0 to rest with the rails and their bounces:
//! re-simulated from the manifest's model, constants and tolerances (the
//! only thing the plane report computes anew).

use super::clip::{arrow, inside, lines, Bx, Chart};
use super::info::PlaneRun;
use crate::report::fig_arm::{draw_links, draw_shoulder, split_legend, table_chart, LEGEND_AT};
use crate::report::plot::*;
use crate::report::util::{fmt_g, min_max, pad, tick};
use airgem_core::goal::impedance;
use airgem_core::slide::Rails;
use airgem_core::task::plane::{self, PlaneShot, X_P0, Y_P0};
use airgem_core::trajectory::sample_each;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Samples of the mallet's path up to the contact.
const PATH_SAMPLES: f64 = 600.0;
/// Poses of the arm drawn before the one at the contact.
pub(crate) const POSES: usize = 4;

/// The earlier poses of the arm (its links' colour, faded).
const C_ARM_LIGHT: Rgb = RGBColor(195, 180, 165);

/// The arm's links: shoulder O, elbow A, mallet B, m.
type Links = [[f64; 2]; 3];

/// What the figure draws.
pub(crate) struct ArmFigure {
    /// The dynamics model, for the title.
    pub model: String,
    /// The puck's start P0, m.
    pub p0: [f64; 2],
    /// The target, m.
    pub target: [f64; 2],
    /// Mallet and puck radii, m.
    pub radii: (f64, f64),
    /// The rails, if any.
    pub rails: Option<Rails>,
    /// The shot at q*, or why it failed.
    pub shot: Result<PlaneShot, String>,
    /// Poses before the contact: (t s, links).
    pub poses: Vec<(f64, Links)>,
    /// The arm at the contact.
    pub contact_pose: Option<Links>,
    /// The mallet's path from t = 0 to the contact, m.
    pub path: Vec<(f64, f64)>,
    /// The puck's path: P0, the bounce points, the rest point, m.
    pub puck_path: Vec<[f64; 2]>,
    /// What could not be computed (besides a failed shot).
    pub problems: Vec<String>,
}

fn links(length: f64, state: &[f64; 4], mallet: [f64; 2]) -> Links {
    let (s1, c1) = state[0].sin_cos();
    [[0.0, 0.0], [length * s1, length * c1], mallet]
}

/// Re-simulate the shot at q* for the figure.
pub(crate) fn prepare(run: &PlaneRun) -> ArmFigure {
    let cfg = &run.cfg;
    let q = run.q_star;
    let p = &cfg.problem;
    let mut problems = Vec::new();
    let shot = plane::shoot(&q, cfg).map_err(|e| e.to_string());
    let t_end = match &shot {
        Ok(s) if s.contact_time.is_finite() && s.contact_time > 0.0 => s.contact_time,
        _ => p.horizon,
    };
    let mut samples = Vec::new();
    if t_end.is_finite() && t_end > 0.0 {
        let law = impedance(&q);
        let r = sample_each(
            p.model,
            p.arm,
            &law,
            p.initial,
            t_end,
            t_end / PATH_SAMPLES,
            &cfg.solver.ode,
            &mut |s| samples.push(s),
        );
        if let Err(e) = r {
            problems.push(format!("the arm's motion could not be sampled: {e}"));
        }
    }
    let path = samples.iter().map(|s| (s.mallet[0], s.mallet[1])).collect();
    let poses = if samples.is_empty() {
        Vec::new()
    } else {
        (0..POSES)
            .map(|k| {
                let s = &samples[k * (samples.len() - 1) / POSES];
                (s.t, links(p.arm.length, &s.state, s.mallet))
            })
            .collect()
    };
    let contact_pose = match plane::shoot_generic::<f64>(&q, cfg) {
        Ok(c) => Some(links(p.arm.length, &c.state, c.mallet)),
        Err(_) => None,
    };
    let p0 = [q[X_P0], q[Y_P0]];
    let mut puck_path = Vec::new();
    if let Ok(s) = &shot {
        match plane::puck_legs(&q, cfg) {
            Ok((_, legs)) => {
                puck_path.extend(legs.iter().map(|l| l.start));
                puck_path.push(s.rest);
            }
            Err(e) => problems.push(format!("the puck's legs could not be computed: {e}")),
        }
    }
    ArmFigure {
        model: p.model.to_string(),
        p0,
        target: run.target,
        radii: (p.task.mallet_radius, p.task.puck_radius),
        rails: p.task.rails,
        shot,
        poses,
        contact_pose,
        path,
        puck_path,
        problems,
    }
}

/// `n bounces`, in words.
pub(crate) fn bounces(n: usize) -> String {
    match n {
        0 => "no bounce".to_string(),
        1 => "1 bounce".to_string(),
        n => format!("{n} bounces"),
    }
}

/// A circle of radius `r` about `c` as a polyline.
fn circle(c: [f64; 2], r: f64) -> Vec<(f64, f64)> {
    (0..=120)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 120.0;
            (c[0] + r * a.cos(), c[1] + r * a.sin())
        })
        .collect()
}

impl ArmFigure {
    /// The rails' segments within the y-range from `y_lo`.
    fn rail_segments(&self, y_lo: f64) -> Vec<[(f64, f64); 2]> {
        self.rails.map_or(Vec::new(), |r| {
            vec![
                [(r.x[0], y_lo), (r.x[0], r.y_max)],
                [(r.x[0], r.y_max), (r.x[1], r.y_max)],
                [(r.x[1], r.y_max), (r.x[1], y_lo)],
            ]
        })
    }

    fn legend(&self, zoom: bool) -> Vec<(Swatch, Rgb, String)> {
        let mut l = Vec::new();
        let contact = self.shot.as_ref().ok().map(|s| s.contact_time);
        if !zoom {
            l.push((
                Swatch::Line(2),
                C_BLUE,
                match contact {
                    Some(t) => format!("mallet path B(t), 0 to the contact at {} s", tick(t)),
                    None => "mallet path B(t) over the horizon".to_string(),
                },
            ));
            if !self.poses.is_empty() {
                l.push((
                    Swatch::Line(2),
                    C_ARM_LIGHT,
                    format!(
                        "the arm at t = {} s",
                        self.poses
                            .iter()
                            .map(|p| tick(p.0))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        }
        if self.contact_pose.is_some() {
            l.push((
                Swatch::Line(4),
                C_ARM,
                "the arm at the contact: O–A–B".to_string(),
            ));
        }
        if zoom {
            l.push((
                Swatch::Line(2),
                C_BLUE,
                format!("mallet disc, r_m = {} m", tick(self.radii.0)),
            ));
            l.push((
                Swatch::Line(2),
                BLACK_RGB,
                format!("puck disc at P0, r_p = {} m", tick(self.radii.1)),
            ));
            if let Ok(s) = &self.shot {
                l.push((
                    Swatch::Line(3),
                    C_PURPLE,
                    format!(
                        "mallet velocity v_B, |v_B| = {} m/s",
                        fmt_g(s.v_mallet[0].hypot(s.v_mallet[1]), 4)
                    ),
                ));
                l.push((
                    Swatch::Line(3),
                    C_ORANGE,
                    format!(
                        "puck launch velocity, {} m/s",
                        fmt_g(s.v_puck[0].hypot(s.v_puck[1]), 4)
                    ),
                ));
                l.push((Swatch::Dashed(1), C_GREY, "line of centres n".to_string()));
            }
        } else {
            l.push((
                Swatch::Dot(5),
                BLACK_RGB,
                format!(
                    "puck at P0 = ({}, {}) m",
                    tick(self.p0[0]),
                    tick(self.p0[1])
                ),
            ));
            if self.puck_path.len() >= 2 {
                l.push((
                    Swatch::Line(2),
                    C_ORANGE,
                    "the puck's path to rest".to_string(),
                ));
            }
            if let Ok(s) = &self.shot {
                l.push((
                    Swatch::Cross,
                    C_ORANGE,
                    match self.rails {
                        Some(_) => format!(
                            "rest point ({}, {}) m, {}",
                            fmt_g(s.rest[0], 6),
                            fmt_g(s.rest[1], 6),
                            bounces(s.bounces)
                        ),
                        None => format!(
                            "rest point ({}, {}) m",
                            fmt_g(s.rest[0], 6),
                            fmt_g(s.rest[1], 6)
                        ),
                    },
                ));
            }
            l.push((
                Swatch::Dot(4),
                C_RED,
                format!(
                    "target ({}, {}) m",
                    tick(self.target[0]),
                    tick(self.target[1])
                ),
            ));
            if self.rails.is_some() {
                l.push((Swatch::Line(4), C_GREY, "rails".to_string()));
            }
            if self.shot.as_ref().is_ok_and(|s| s.bounces > 0) {
                l.push((Swatch::Dot(5), C_GREY, "bounce off a rail".to_string()));
            }
        }
        l
    }

    /// One panel: the whole scene, or (`zoom`) the contact.
    fn panel<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, zoom: bool) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let title = if zoom {
            "the contact (zoomed)"
        } else {
            "the table: arm, mallet path and the puck to rest"
        };
        if zoom && self.shot.is_err() {
            let why = self.shot.as_ref().err().cloned().unwrap_or_default();
            return message_panel(area, title, &["the shot at q* failed:".to_string(), why]);
        }
        let ((x0, x1), (y0, y1)) = self.extent(zoom);
        let legend = self.legend(zoom);
        let rows = self.legend(false).len().max(self.legend(true).len()) as i32;
        let (chart_area, legend_area) = split_legend(area, rows);
        let frac = if zoom { 0.0 } else { 0.04 };
        let (mut chart, bx) = table_chart(
            area,
            &chart_area,
            title,
            rows,
            (pad(x0, x1, frac, 0.1), pad(y0, y1, frac, 0.1)),
            ("x [m]", "y [m]"),
        )?;
        self.draw_arm(&mut chart, zoom, bx)?;
        if zoom {
            if let Ok(s) = &self.shot {
                self.draw_contact(&mut chart, s, bx)?;
            }
        } else {
            self.draw_table_marks(&mut chart)?;
        }
        legend_box(&legend_area, LEGEND_AT, &legend)?;
        Ok(())
    }

    /// A panel's data ranges before padding: the contact's neighbourhood
    /// (`zoom`), or the arm, the paths, the rails and the marks.
    fn extent(&self, zoom: bool) -> ((f64, f64), (f64, f64)) {
        let (r_m, r_p) = self.radii;
        let mut xs: Vec<f64> = Vec::new();
        let mut ys: Vec<f64> = Vec::new();
        if zoom {
            let h = 3.0 * (r_m + r_p);
            xs.extend([self.p0[0] - h, self.p0[0] + h]);
            ys.extend([self.p0[1] - h, self.p0[1] + h]);
        } else {
            for (x, y) in &self.path {
                xs.push(*x);
                ys.push(*y);
            }
            for p in self
                .poses
                .iter()
                .flat_map(|p| p.1)
                .chain(self.contact_pose.into_iter().flatten())
                .chain(self.puck_path.iter().copied())
                .chain([self.p0, self.target, [0.0, 0.0]])
            {
                xs.push(p[0]);
                ys.push(p[1]);
            }
            if let Some(r) = self.rails {
                xs.extend(r.x);
                ys.push(r.y_max);
            }
        }
        (
            min_max(xs).unwrap_or((-1.0, 1.0)),
            min_max(ys).unwrap_or((-1.0, 1.0)),
        )
    }

    /// The rails, the arm (its earlier poses on the table), the mallet's
    /// path, the arm at the contact and the puck's path.
    fn draw_arm<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut Chart<'a, DB>,
        zoom: bool,
        bx: Bx,
    ) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        for seg in self.rail_segments(bx.2) {
            lines(chart, &seg, C_GREY.stroke_width(4), bx, false)?;
        }
        if !zoom {
            for (_, l) in &self.poses {
                let pts: Vec<(f64, f64)> = l.iter().map(|p| (p[0], p[1])).collect();
                lines(chart, &pts, C_ARM_LIGHT.stroke_width(2), bx, false)?;
            }
        }
        lines(chart, &self.path, C_BLUE.stroke_width(2), bx, false)?;
        if let Some(l) = self.contact_pose {
            let pts: Vec<(f64, f64)> = l.iter().map(|p| (p[0], p[1])).collect();
            draw_links(
                chart,
                &pts,
                4,
                !zoom,
                |p| inside(bx, p),
                |c, p| lines(c, p, C_ARM.stroke_width(4), bx, false),
            )?;
        }
        let path: Vec<(f64, f64)> = self.puck_path.iter().map(|p| (p[0], p[1])).collect();
        let style = if zoom {
            C_ORANGE.mix(0.6).stroke_width(1)
        } else {
            C_ORANGE.stroke_width(2)
        };
        lines(chart, &path, style, bx, false)?;
        Ok(())
    }

    /// The zoom panel's contact: the two discs, the line of centres, the
    /// velocities and the contact point.
    fn draw_contact<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut Chart<'a, DB>,
        s: &PlaneShot,
        bx: Bx,
    ) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let (r_m, r_p) = self.radii;
        lines(
            chart,
            &circle(s.mallet, r_m),
            C_BLUE.stroke_width(2),
            bx,
            false,
        )?;
        lines(
            chart,
            &circle(self.p0, r_p),
            BLACK.stroke_width(2),
            bx,
            false,
        )?;
        let reach = r_m + r_p;
        let n = s.normal;
        let centres = [
            (s.mallet[0] - n[0] * reach, s.mallet[1] - n[1] * reach),
            (self.p0[0] + n[0] * reach, self.p0[1] + n[1] * reach),
        ];
        lines(chart, &centres, C_GREY.stroke_width(1), bx, true)?;
        // Both velocities on one scale: the faster is 1.5 (r_m + r_p) long.
        let vmax = s.v_mallet[0]
            .hypot(s.v_mallet[1])
            .max(s.v_puck[0].hypot(s.v_puck[1]));
        if vmax > 0.0 && vmax.is_finite() {
            let k = 1.5 * reach / vmax;
            for (from, v, c) in [
                (s.mallet, s.v_mallet, C_PURPLE),
                (self.p0, s.v_puck, C_ORANGE),
            ] {
                arrow(chart, from, [v[0] * k, v[1] * k], c, bx)?;
            }
        }
        chart.draw_series(std::iter::once(Circle::new(
            (s.contact[0], s.contact[1]),
            3,
            BLACK.filled(),
        )))?;
        Ok(())
    }

    /// The table panel's marks: the rest point, the target, P0, the
    /// shoulder O and the bounces.
    fn draw_table_marks<'a, DB: DrawingBackend + 'a>(&self, chart: &mut Chart<'a, DB>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        if let Ok(s) = &self.shot {
            chart.draw_series(std::iter::once(Cross::new(
                (s.rest[0], s.rest[1]),
                7,
                C_ORANGE.stroke_width(3),
            )))?;
        }
        chart.draw_series(std::iter::once(Circle::new(
            (self.target[0], self.target[1]),
            6,
            C_RED.stroke_width(2),
        )))?;
        chart.draw_series(std::iter::once(Circle::new(
            (self.p0[0], self.p0[1]),
            5,
            BLACK.filled(),
        )))?;
        draw_shoulder(chart)?;
        if let Ok(s) = &self.shot {
            for p in self.puck_path.iter().skip(1).take(s.bounces) {
                chart.draw_series(std::iter::once(Circle::new(
                    (p[0], p[1]),
                    5,
                    C_GREY.filled(),
                )))?;
                chart.draw_series(std::iter::once(Circle::new(
                    (p[0], p[1]),
                    5,
                    BLACK.stroke_width(1),
                )))?;
            }
        }
        Ok(())
    }
}

impl Figure for ArmFigure {
    fn name(&self) -> &'static str {
        "plane_arm"
    }
    fn size(&self) -> (u32, u32) {
        (1250, 820)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(
            &format!("The shot at q* on the table ({} model)", self.model),
            (FONT, CAPTION + 2),
        )?;
        let (w, _) = root.dim_in_pixel();
        let (left, right) = root.split_horizontally(w * 11 / 20);
        self.panel(&left, false)?;
        self.panel(&right, true)?;
        Ok(())
    }
}
