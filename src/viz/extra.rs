//! Series from outside a run, recorded beside its own.

/// Series made outside a run (another run's, a comparison of several), recorded beside its own:
/// each on the run's timeline, in tabs of their own after the run's first.
#[derive(Clone, Debug, Default)]
pub struct ExtraPlots {
    /// Each tab's name and its plots: (plot name, entity). A plot shows the series under its
    /// entity.
    pub tabs: Vec<(String, Vec<(String, String)>)>,
    pub series: Vec<ExtraSeries>,
}

/// One series of [`ExtraPlots`]: entity `<plot entity>/<key>`.
#[derive(Clone, Debug)]
pub struct ExtraSeries {
    pub entity: String,
    /// The legend name, with its unit.
    pub label: String,
    pub color: [u8; 3],
    pub visible: bool,
    /// Times (s) and values, alike in length.
    pub t: Vec<f64>,
    pub values: Vec<f64>,
}
