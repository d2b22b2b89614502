//! `--plot FILE.svg`: the energy of a fairing run against the step, as SVG.

use fair::flow::StepRecord;
use fair::io::write_atomically;
use fair::{Error, Result};
use std::path::Path;

/// Write the plot of `records` to `path` (atomically).
pub fn write_plot(path: &Path, records: &[StepRecord]) -> Result<()> {
    let svg = plot_svg(records)
        .map_err(|e| Error::Output(format!("{}: cannot draw the plot: {e}", path.display())))?;
    write_atomically(path, |w| w.write_all(svg.as_bytes()))
}

/// Energy (and monitored energy, where it differs) against the step, log scale when the
/// energies span more than a factor of 10; rejected steps marked with crosses.
fn plot_svg(records: &[StepRecord]) -> std::result::Result<String, Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 500)).into_drawing_area();
        root.fill(&WHITE)?;
        let values: Vec<f64> = records
            .iter()
            .flat_map(|r| std::iter::once(r.energy).chain(r.willmore_energy))
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(0.0, f64::max);
        let (lo, hi) = if lo.is_finite() && hi > lo {
            (lo, hi)
        } else if lo.is_finite() {
            (lo * 0.9, lo * 1.1 + 1e-300)
        } else {
            (0.1, 1.0)
        };
        let last = records.last().map_or(1, |r| r.step.max(1)) as f64;
        let monitored_differs = records.iter().any(|r| {
            r.willmore_energy
                .is_some_and(|w| (w - r.energy).abs() > 1e-12 * r.energy.abs())
        });
        let accepted: Vec<(f64, f64)> = records
            .iter()
            .filter(|r| r.accepted)
            .map(|r| (r.step as f64, r.energy))
            .collect();
        let rejected: Vec<(f64, f64)> = records
            .iter()
            .filter(|r| !r.accepted)
            .map(|r| (r.step as f64, r.energy))
            .collect();
        let monitored: Vec<(f64, f64)> = records
            .iter()
            .filter(|r| r.accepted)
            .filter_map(|r| r.willmore_energy.map(|w| (r.step as f64, w)))
            .collect();
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc("step")
                    .y_desc("energy")
                    .draw()?;
                chart
                    .draw_series(LineSeries::new(accepted.iter().copied(), &BLUE))?
                    .label("energy (minimised)")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
                chart.draw_series(accepted.iter().map(|&p| Circle::new(p, 3, BLUE.filled())))?;
                if !rejected.is_empty() {
                    chart
                        .draw_series(rejected.iter().map(|&p| Cross::new(p, 5, RED)))?
                        .label("rejected step")
                        .legend(|(x, y)| Cross::new((x + 10, y), 5, RED));
                }
                if monitored_differs {
                    chart
                        .draw_series(LineSeries::new(monitored.iter().copied(), &GREEN))?
                        .label("willmore_energy (monitored)")
                        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREEN));
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .draw()?;
            }};
        }
        let caption = "fair: energy against step";
        if hi / lo > 10.0 {
            draw!(ChartBuilder::on(&root)
                .caption(caption, ("sans-serif", 20))
                .margin(15)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..last, (lo * 0.9..hi * 1.1).log_scale())?);
        } else {
            let pad = 0.05 * (hi - lo);
            draw!(ChartBuilder::on(&root)
                .caption(caption, ("sans-serif", 20))
                .margin(15)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..last, (lo - pad)..(hi + pad))?);
        }
        root.present()?;
    }
    Ok(svg)
}
