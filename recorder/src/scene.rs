//! What a first-time viewer sees: entity paths, series names and colours,
//! the run's metadata as a document, and the layout (blueprint).

use rerun::blueprint::{
    Blueprint, Horizontal, Spatial2DView, TextDocumentView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::{RecordingStream, RecordingStreamResult, SeriesLines};
use wire::{ControllerFile, PlantFile};

/// The application id of every recording of the project.
pub const APPLICATION_ID: &str = "pdp_stack";

/// True positions, one series per coordinate.
pub const POSITION: &str = "plant/position";
/// True velocities.
pub const VELOCITY: &str = "plant/velocity";
/// Sensor positions (measurement plus noise).
pub const SENSOR_POSITION: &str = "sensor/position";
/// Sensor velocities.
pub const SENSOR_VELOCITY: &str = "sensor/velocity";
/// The injected position noise (sensor minus true, same tick).
pub const NOISE: &str = "sensor/noise";
/// The controller's command.
pub const COMMAND: &str = "controller/command";
/// Hop latencies of each command, us.
pub const LATENCY: &str = "timing/latency_us";
/// Deadline misses so far.
pub const MISSES: &str = "misses/deadline_misses";
/// Plant events and the recorder's own notes, as a text log.
pub const EVENTS: &str = "events";
/// The run's metadata (static).
pub const RUN: &str = "run";
/// The mechanism's links.
pub const LINKS: &str = "mechanism/links";
/// The mechanism's joints.
pub const JOINTS: &str = "mechanism/joints";
/// The cart (DIP only).
pub const CART: &str = "mechanism/cart";

/// Names of the latency series.
pub const LATENCY_SERIES: [&str; 3] = ["plant to noise", "noise to command", "loop (plant to command)"];

const PALETTE: [[u8; 3]; 8] = [
    [228, 26, 28],
    [55, 126, 184],
    [77, 175, 74],
    [152, 78, 163],
    [255, 127, 0],
    [166, 86, 40],
    [247, 129, 191],
    [153, 153, 153],
];

fn lines(names: impl IntoIterator<Item = String>) -> SeriesLines {
    let names: Vec<String> = names.into_iter().collect();
    let colors: Vec<[u8; 3]> = (0..names.len()).map(|i| PALETTE[i % PALETTE.len()]).collect();
    SeriesLines::new().with_names(names).with_colors(colors)
}

/// Logs the static styling: series names per entity.
pub fn log_styling(rec: &RecordingStream, coordinates: &[String], inputs: usize) -> RecordingStreamResult<()> {
    let named = |suffix: &str| coordinates.iter().map(|c| format!("{c}{suffix}")).collect::<Vec<_>>();
    rec.log_static(POSITION, &lines(named("")))?;
    rec.log_static(VELOCITY, &lines(named(" rate")))?;
    rec.log_static(SENSOR_POSITION, &lines(named(" (sensor)")))?;
    rec.log_static(SENSOR_VELOCITY, &lines(named(" rate (sensor)")))?;
    rec.log_static(NOISE, &lines(named(" noise")))?;
    rec.log_static(COMMAND, &lines((0..inputs).map(|i| format!("u{i}"))))?;
    rec.log_static(LATENCY, &lines(LATENCY_SERIES.map(String::from)))?;
    rec.log_static(MISSES, &lines(["deadline misses".to_owned()]))?;
    Ok(())
}

/// The run's metadata as Markdown: plant, controller law and gains, and the
/// launcher's notes (mode, rate, noise, seed).
pub fn run_document(
    plant_path: &str,
    plant: &PlantFile,
    controller: Option<(&str, &ControllerFile)>,
    notes: &[String],
) -> String {
    let inputs = match plant.inputs() {
        1 => "1 input".to_owned(),
        m => format!("{m} inputs"),
    };
    let mut md = format!(
        "# Run\n\n**Plant** `{plant_path}`: {} coordinates ({}), {inputs}.\n\n",
        plant.dof(),
        plant.coordinates().join(", ")
    );
    if let Some((path, c)) = controller {
        md.push_str(&format!("**Controller** `{path}`"));
        if let Some(pdp) = &c.pdp {
            md.push_str(&format!(
                ": PDP, u = -P q(t) - D q(t - tau), tau = {} s\n\n- P = {:?}\n- D = {:?}\n",
                pdp.tau_s, pdp.position_gain, pdp.delayed_gain
            ));
        } else if let Some(lqr) = &c.lqr {
            md.push_str(&format!(": LQR, u = -K [q; q']\n\n- K = {:?}\n", lqr.state_gain));
        }
        if let Some(a) = c.abscissa {
            md.push_str(&format!("- designed spectral abscissa {a:.6} 1/s\n"));
        }
        md.push('\n');
    }
    for n in notes {
        md.push_str(&format!("- {n}\n"));
    }
    md
}

/// The layout: the mechanism, the events and the metadata on the left; true
/// angles, sensor and noise, command and latency on the right; the time
/// panel on simulated time.
pub fn blueprint(has_mechanism: bool) -> Blueprint {
    let mut left = Vec::new();
    if has_mechanism {
        left.push(Spatial2DView::new("mechanism").with_origin("mechanism").into());
    }
    left.push(TextLogView::new("events").with_origin(EVENTS).into());
    left.push(TextDocumentView::new("run").with_origin(RUN).into());
    let shares: Vec<f32> = if has_mechanism { vec![3.0, 1.5, 1.5] } else { vec![1.0, 1.0] };
    let right = Vertical::new([
        TimeSeriesView::new("positions: true and sensed")
            .with_origin("/")
            .with_contents([format!("+ /{POSITION}"), format!("+ /{SENSOR_POSITION}")])
            .into(),
        TimeSeriesView::new("injected noise").with_origin(NOISE).into(),
        TimeSeriesView::new("command").with_origin(COMMAND).into(),
        TimeSeriesView::new("loop latency, us").with_origin("timing").into(),
        TimeSeriesView::new("deadline misses").with_origin("misses").into(),
    ])
    .with_row_shares([3.0, 2.0, 2.0, 2.0, 1.0]);
    Blueprint::new(
        Horizontal::new([Vertical::new(left).with_row_shares(shares).into(), right.into()])
            .with_column_shares([1.0, 2.0]),
    )
    .with_time_panel(TimePanel::new().with_timeline("sim_time"))
}
