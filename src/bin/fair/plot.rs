//! `--plot FILE.svg`: the energy of a fairing run against the step, as SVG.
//!
//! The minimised energy is drawn on a log axis (left; a first step that lowers it 6× does
//! not flatten the rest), against integer steps, with rejected steps as red crosses at the
//! energy they were rejected with. The monitored W_h has its own linear axis (right), with
//! the smooth reference marked when it is known: 4π, the Willmore energy of a round sphere
//! and the least any closed genus-0 surface has, drawn when the mesh is one closed,
//! oriented genus-0 component (the value a `--converge` run tends to).

use fair::flow::StepRecord;
use fair::io::write_atomically;
use fair::mesh::Topology;
use fair::{Error, Result, TriMesh};
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

type PlotResult<T> = std::result::Result<T, Box<dyn std::error::Error>>;

/// Write the plot of `records` to `path` (atomically); `mesh` (any state of the faired
/// mesh: the flow keeps its faces) decides whether the 4π reference applies.
pub fn write_plot(path: &Path, records: &[StepRecord], mesh: &TriMesh) -> Result<()> {
    let svg = plot_svg(records, smooth_reference(mesh))
        .map_err(|e| Error::Output(format!("{}: cannot draw the plot: {e}", path.display())))?;
    write_atomically(path, |w| w.write_all(svg.as_bytes()))
}

/// The smooth Willmore energy the monitored W_h is compared with: 4π for one closed,
/// consistently oriented genus-0 component, otherwise unknown.
pub fn smooth_reference(mesh: &TriMesh) -> Option<f64> {
    let topology = Topology::build(mesh);
    (topology.num_components == 1 && topology.is_closed() && topology.genus(mesh) == Some(0))
        .then_some(4.0 * std::f64::consts::PI)
}

/// The series of a plot, split from the records.
struct Series {
    /// (step, log₁₀ energy) of accepted steps.
    accepted: Vec<(i32, f64)>,
    /// (step, log₁₀ energy) of rejected steps.
    rejected: Vec<(i32, f64)>,
    /// (step, W_h) of accepted steps.
    monitored: Vec<(i32, f64)>,
    last_step: i32,
}

impl Series {
    fn from_records(records: &[StepRecord]) -> Series {
        let point = |r: &StepRecord, v: f64| (r.step as i32, v);
        let log_point = |r: &StepRecord, v: f64| (r.step as i32, v.log10());
        let positive = |v: &f64| v.is_finite() && *v > 0.0;
        Series {
            accepted: records
                .iter()
                .filter(|r| r.accepted && positive(&r.energy))
                .map(|r| log_point(r, r.energy))
                .collect(),
            rejected: records
                .iter()
                .filter(|r| !r.accepted && positive(&r.energy))
                .map(|r| log_point(r, r.energy))
                .collect(),
            monitored: records
                .iter()
                .filter(|r| r.accepted)
                .filter_map(|r| {
                    r.willmore_energy
                        .filter(|w| w.is_finite())
                        .map(|w| point(r, w))
                })
                .collect(),
            last_step: records.last().map_or(1, |r| r.step.max(1)) as i32,
        }
    }

    /// The log axis's range in log₁₀ of the energy: every energy drawn, padded by 4% of
    /// the span (at least a factor 1.02 either way).
    fn energy_range(&self) -> Range<f64> {
        let values = self.accepted.iter().chain(&self.rejected).map(|p| p.1);
        let (lo, hi) = min_max(values).unwrap_or((-1.0, 0.0));
        let pad = (0.04 * (hi - lo)).max(1.02f64.log10());
        (lo - pad)..(hi + pad)
    }

    /// The W_h axis's range, the reference included, padded by 5% of the span.
    fn monitor_range(&self, reference: Option<f64>) -> Range<f64> {
        let values = self.monitored.iter().map(|p| p.1).chain(reference);
        let (lo, hi) = min_max(values).unwrap_or((0.0, 1.0));
        let pad = if hi > lo {
            0.05 * (hi - lo)
        } else {
            0.05 * hi.abs().max(1.0)
        };
        (lo - pad)..(hi + pad)
    }
}

/// `v` with four significant digits, in scientific notation outside 0.01..10⁵.
fn significant(v: f64) -> String {
    if v > 0.0 && (0.01..1e5).contains(&v) {
        let decimals = (3 - v.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

fn min_max(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// The SVG text of the plot.
fn plot_svg(records: &[StepRecord], reference: Option<f64>) -> PlotResult<String> {
    let series = Series::from_records(records);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 500)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root, &series, reference)?;
        root.present()?;
    }
    Ok(svg)
}

fn draw(
    root: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    series: &Series,
    reference: Option<f64>,
) -> PlotResult<()> {
    let has_monitor = !series.monitored.is_empty();
    let mut chart = ChartBuilder::on(root)
        .caption("fair: energy against step", ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .right_y_label_area_size(if has_monitor { 80 } else { 0 })
        .build_cartesian_2d(0..series.last_step, series.energy_range())?
        .set_secondary_coord(0..series.last_step, series.monitor_range(reference));
    chart
        .configure_mesh()
        .x_desc("step")
        .y_desc("energy (minimised, log scale)")
        .x_labels((series.last_step as usize + 1).min(12))
        .x_label_formatter(&|x| format!("{x}"))
        .y_labels(8)
        .y_label_formatter(&|y| significant(10f64.powf(*y)))
        .draw()?;
    chart
        .draw_series(LineSeries::new(
            series.accepted.iter().copied(),
            BLUE.stroke_width(2),
        ))?
        .label("energy (minimised)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    chart.draw_series(
        series
            .accepted
            .iter()
            .map(|&p| Circle::new(p, 3, BLUE.filled())),
    )?;
    if !series.rejected.is_empty() {
        chart
            .draw_series(
                series
                    .rejected
                    .iter()
                    .map(|&p| Cross::new(p, 6, RED.stroke_width(2))),
            )?
            .label("rejected step")
            .legend(|(x, y)| Cross::new((x + 10, y), 5, RED.stroke_width(2)));
    }
    if has_monitor {
        draw_monitor(&mut chart, series, reference)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// W_h on the right axis, and the smooth reference as a dashed line.
fn draw_monitor(
    chart: &mut plotters::chart::DualCoordChartContext<
        '_,
        SVGBackend<'_>,
        Cartesian2d<plotters::coord::types::RangedCoordi32, plotters::coord::types::RangedCoordf64>,
        Cartesian2d<plotters::coord::types::RangedCoordi32, plotters::coord::types::RangedCoordf64>,
    >,
    series: &Series,
    reference: Option<f64>,
) -> PlotResult<()> {
    let green = RGBColor(0, 140, 60);
    chart
        .configure_secondary_axes()
        .y_desc("W_h (monitored)")
        .label_style(("sans-serif", 13).into_font().color(&green))
        .y_label_formatter(&|y| format!("{y:.4}"))
        .draw()?;
    chart
        .draw_secondary_series(LineSeries::new(
            series.monitored.iter().copied(),
            green.stroke_width(2),
        ))?
        .label("W_h (monitored, right axis)")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], green.stroke_width(2)));
    if let Some(w) = reference {
        chart
            .draw_secondary_series(DashedLineSeries::new(
                [(0, w), (series.last_step, w)],
                8,
                5,
                green.mix(0.7).stroke_width(1),
            ))?
            .label("4π: round sphere (smooth W)")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], green.mix(0.7)));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use fair::flow::StepKind;

    fn record(step: usize, energy: f64, w: f64, accepted: bool) -> StepRecord {
        StepRecord {
            step,
            kind: if step == 0 {
                StepKind::Initial
            } else {
                StepKind::Implicit
            },
            tau: 1.0,
            step_size: 1.0,
            energy,
            willmore_energy: Some(w),
            grad_norm: 1.0,
            max_displacement: 0.0,
            accepted,
            seconds: step as f64,
            flow_time: step as f64,
        }
    }

    /// The texts of the SVG's `<text>` elements.
    fn texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| {
                t.split_once('>')
                    .and_then(|(_, rest)| rest.split_once("</text>"))
            })
            .map(|(text, _)| text.trim().to_string())
            .collect()
    }

    #[test]
    fn log_axis_integer_steps_rejections_and_reference() {
        let records = [
            record(0, 600.0, 14.0, true),
            record(1, 100.0, 13.0, true),
            record(2, 150.0, 13.0, false),
            record(3, 99.0, 12.8, true),
        ];
        let svg = plot_svg(&records, Some(4.0 * std::f64::consts::PI)).unwrap();
        let labels = texts(&svg);
        assert!(labels.iter().any(|t| t == "rejected step"), "{labels:?}");
        assert!(labels.iter().any(|t| t.starts_with("4π")), "{labels:?}");
        assert!(labels.iter().any(|t| t.starts_with("W_h")), "{labels:?}");
        // Step ticks are whole numbers.
        for step in ["0", "1", "2", "3"] {
            assert!(
                labels.iter().any(|t| t == step),
                "no tick {step}: {labels:?}"
            );
        }
        assert!(
            !labels.iter().any(|t| t == "0.5" || t == "1.5"),
            "half steps: {labels:?}"
        );
        // The energy axis spans 99..600 in log steps: its ticks are not evenly spaced in value.
        let ticks: Vec<f64> = labels
            .iter()
            .filter_map(|t| t.parse::<f64>().ok())
            .filter(|&v| v > 90.0)
            .collect();
        assert!(ticks.len() >= 4, "{ticks:?}");
        let ratios: Vec<f64> = ticks.windows(2).map(|w| w[1] / w[0]).collect();
        assert!(
            ratios.windows(2).all(|r| (r[0] - r[1]).abs() < 0.02 * r[0]),
            "log ticks have a constant ratio: {ticks:?}"
        );
        let none = plot_svg(&records[..2], None).unwrap();
        assert!(!texts(&none)
            .iter()
            .any(|t| t.starts_with("4π") || t == "rejected step"));
    }

    #[test]
    fn the_reference_is_known_for_one_closed_genus_zero_component() {
        assert!(smooth_reference(&fair::scenes::icosphere(2)).is_some());
        let torus = fair::scenes::torus(&fair::scenes::TorusParams {
            major_radius: 2.0,
            minor_radius: 1.0,
            nu: 12,
            nv: 6,
            jitter: 0.0,
            seed: 1,
        });
        assert!(smooth_reference(&torus).is_none(), "genus 1");
        assert!(
            smooth_reference(&fair::scenes::sphere_without_cap(2, 0.7)).is_none(),
            "open"
        );
        let mut two = fair::scenes::icosphere(1);
        let other = fair::scenes::icosphere(1);
        let n = two.num_vertices();
        two.positions.extend(
            other
                .positions
                .iter()
                .map(|p| p + fair::Vec3::new(3.0, 0.0, 0.0)),
        );
        two.faces
            .extend(other.faces.iter().map(|f| f.map(|v| v + n)));
        assert!(smooth_reference(&two).is_none(), "two spheres");
    }
}
