//! Renders a small sagging cloth and an energy plot for a visual check:
//! `cargo run -p sprung-render --example render_check [OUT_DIR]` (default /tmp).

use std::path::PathBuf;

use sprung_render::{
    Frame, Panel, Series, Topology, ViewOptions, plot_panels, plot_series, render_gif, render_png,
};

/// Grid side length in particles.
const N: usize = 12;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "/tmp".into()));
    let spacing = 0.1f32;
    let mut edges = Vec::new();
    let mut rest = Vec::new();
    let mut triangles = Vec::new();
    let id = |i: usize, j: usize| (i * N + j) as u32;
    for i in 0..N {
        for j in 0..N {
            if j + 1 < N {
                edges.push([id(i, j), id(i, j + 1)]);
                rest.push(spacing);
            }
            if i + 1 < N {
                edges.push([id(i, j), id(i + 1, j)]);
                rest.push(spacing);
            }
            if i + 1 < N && j + 1 < N {
                triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    }
    // Pin the two corners of the first row.
    let mut pinned = vec![false; N * N];
    pinned[id(0, 0) as usize] = true;
    pinned[id(0, N - 1) as usize] = true;
    let frames: Vec<Frame> = (0..20)
        .map(|k| {
            let s = k as f32 / 19.0;
            let positions = (0..N * N)
                .map(|p| {
                    let (i, j) = (p / N, p % N);
                    let u = j as f32 / (N - 1) as f32 - 0.5;
                    let x = (j as f32 - (N - 1) as f32 / 2.0) * spacing * (1.0 - 0.08 * s);
                    // Sags along the free direction, a parabola across it.
                    let z = i as f32 * spacing * (1.0 - 0.3 * s);
                    let y = -(i as f32 * spacing) * 0.9 * s - 0.25 * s * (0.25 - u * u) * 4.0;
                    [x, y, z]
                })
                .collect();
            Frame {
                t: k as f64 * 0.05,
                positions,
            }
        })
        .collect();
    let topo = Topology {
        edges: &edges,
        rest_lengths: Some(&rest),
        triangles: &triangles,
        pinned: &pinned,
        ..Topology::default()
    };
    let opts = ViewOptions {
        title: Some("render check: 12x12 cloth".into()),
        ..ViewOptions::default()
    };
    render_gif(&dir.join("render_check.gif"), &topo, &frames, &opts)?;
    if let Some(last) = frames.last() {
        render_png(&dir.join("render_check.png"), &topo, last, &opts)?;
    }
    let t: Vec<f64> = (0..400).map(|i| i as f64 * 0.01).collect();
    let kinetic: Vec<f64> = t
        .iter()
        .map(|t| 2.0 * (1.0 + (6.0 * t).cos()) * (-0.3 * t).exp())
        .collect();
    let potential: Vec<f64> = t
        .iter()
        .zip(&kinetic)
        .map(|(t, k)| 5.0 - k - 0.05 * t)
        .collect();
    let total: Vec<f64> = kinetic.iter().zip(&potential).map(|(a, b)| a + b).collect();
    let series = vec![
        Series {
            name: "kinetic".into(),
            values: kinetic,
        },
        Series {
            name: "potential".into(),
            values: potential,
        },
        Series {
            name: "total".into(),
            values: total,
        },
    ];
    plot_series(
        &dir.join("plot_check.png"),
        "energy: render check",
        &t,
        &series,
    )?;
    let panels: Vec<Panel> = ["explicit euler", "semi-implicit euler", "verlet"]
        .iter()
        .enumerate()
        .map(|(k, name)| Panel {
            title: name.to_string(),
            t: t.clone(),
            series: series
                .iter()
                .map(|s| Series {
                    name: s.name.clone(),
                    values: s
                        .values
                        .iter()
                        .zip(&t)
                        .map(|(v, t)| v * (1.0 + 0.05 * k as f64 * t))
                        .collect(),
                })
                .collect(),
        })
        .collect();
    plot_panels(
        &dir.join("compare_check.png"),
        "integrators compared",
        &panels,
    )?;
    println!(
        "wrote {}/render_check.gif, render_check.png, plot_check.png, compare_check.png",
        dir.display()
    );
    Ok(())
}
