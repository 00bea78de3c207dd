//! What the viewer shows and where: entity paths (units in their names) and the blueprint.

use rerun::blueprint::{
    BarChartView, Blueprint, Grid, Horizontal, TextDocumentView, TextLogView, TimeSeriesView, Vertical,
};

/// Entity paths of the live view.
pub mod entity {
    /// Load cell force (net force F_Ne), N.
    pub const LOAD_CELL: &str = "rig/force/load_cell_N";
    /// The flex plate alone, k·x, N.
    pub const SPRING: &str = "rig/force/spring_kx_N";
    /// Line 1 pressure, bar.
    pub const P1: &str = "rig/pressure/p1_bar";
    /// Line 2 pressure, bar.
    pub const P2: &str = "rig/pressure/p2_bar";
    /// Test machine LVDT, mm.
    pub const LVDT_MACHINE: &str = "rig/displacement/test_machine_lvdt_mm";
    /// Cylinder extension LVDT, mm.
    pub const LVDT_CYLINDER: &str = "rig/displacement/cylinder_lvdt_mm";
    /// Resolver angle, rad.
    pub const RESOLVER: &str = "rig/resolver_angle_rad";
    /// Motor speed, rad/s.
    pub const SPEED: &str = "motor/speed_rad_per_s";
    /// Motor current, A.
    pub const CURRENT: &str = "motor/current_A";
    /// Torque demand from the controller, N·m.
    pub const DEMAND: &str = "motor/torque/demand_Nm";
    /// Torque the drive applied, N·m.
    pub const APPLIED: &str = "motor/torque/applied_Nm";
    /// Round trip of the applied command, µs.
    pub const ROUND_TRIP: &str = "loop/round_trip_us";
    /// Deadline misses so far.
    pub const MISSES: &str = "loop/deadline_misses";
    /// Events: misses, safe state, losses.
    pub const EVENTS: &str = "loop/events";
    /// Histogram of the round trip.
    pub const HISTOGRAM: &str = "loop/round_trip_histogram";
    /// What the view is (decimated or full rate), counts.
    pub const ABOUT: &str = "about";
}

/// The live view's layout: forces on top, then pressures and torques, then the rest.
pub fn live_blueprint() -> Blueprint {
    let series = |name: &str, contents: &[&str]| {
        TimeSeriesView::new(name).with_contents(contents.iter().map(|c| format!("+ {c}")))
    };
    Blueprint::new(Vertical::new([
        series("Force (N): load cell and the spring alone (k·x)", &["rig/force/**"]).into(),
        Horizontal::new([
            series("Pressures (bar)", &["rig/pressure/**"]).into(),
            series("Torque (N·m): demand and applied", &["motor/torque/**"]).into(),
        ])
        .into(),
        Grid::new([
            series("Displacement (mm): LVDTs", &["rig/displacement/**"]).into(),
            series("Motor speed (rad/s)", &[entity::SPEED]).into(),
            series("Motor current (A)", &[entity::CURRENT]).into(),
            series("Resolver (rad)", &[entity::RESOLVER]).into(),
        ])
        .with_grid_columns(4)
        .into(),
        Horizontal::new([
            series("Round trip (µs) and misses", &[entity::ROUND_TRIP, entity::MISSES]).into(),
            BarChartView::new("Round-trip histogram (count per µs bin)")
                .with_contents([format!("+ {}", entity::HISTOGRAM)])
                .into(),
            TextLogView::new("Events").with_contents([format!("+ {}", entity::EVENTS)]).into(),
            TextDocumentView::new("About this view").with_contents([format!("+ {}", entity::ABOUT)]).into(),
        ])
        .into(),
    ]))
}

/// The experiments' layout: the sweeps and the Bode plots.
pub fn experiment_blueprint() -> Blueprint {
    let series = |name: &str, contents: &str| TimeSeriesView::new(name).with_contents([format!("+ {contents}")]);
    Blueprint::new(Vertical::new([
        Horizontal::new([
            series("Passive apparent stiffness (kN/mm) vs frequency (Figure 20)", "passive/**").into(),
            series("Active apparent stiffness (kN/mm) vs frequency (Figure 21)", "active/stiffness/**").into(),
        ])
        .into(),
        Horizontal::new([
            series("Torque for minimum force (N·m) vs frequency (Table 4)", "active/torque/**").into(),
            series("Required torque per displacement |T/X| (N·m/m), eqs 6 and 10", "bode/torque/**").into(),
            series("Passive force per displacement |F/X| (N/m), eqs 7 and 11", "bode/force/**").into(),
        ])
        .into(),
    ]))
}

/// The period log's layout: force, torque and ticks, one above the other.
pub fn periods_blueprint() -> Blueprint {
    let series = |name: &str, contents: &str| TimeSeriesView::new(name).with_contents([format!("+ {contents}")]);
    Blueprint::new(Vertical::new([
        series("Force per period (N): the net force's fundamental and RMS, the plate alone (k·X)", "periods/force/**")
            .into(),
        series("Applied torque per period (N·m): peak, RMS, mean", "periods/torque/**").into(),
        series("Ticks per period: safe state, missed, commands refused", "periods/ticks/**").into(),
    ]))
}
