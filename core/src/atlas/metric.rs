//! The metrics an atlas can map.

use super::{AtlasError, CellSummary};

/// A cell metric (a column of the atlas CSV).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Metric {
    /// First entry into the switching set (s).
    FirstEntryTime,
    /// Settling time (s).
    SettlingTime,
    /// Fraction of the time the control is active.
    ActiveFraction,
    /// ∫ (v² + ω²) dt.
    EffortL2,
    /// ∫ (|v| + |ω|) dt.
    EffortL1,
    /// Peak |v| (m/s).
    PeakV,
    /// Peak |ω| (rad/s).
    PeakOmega,
    /// Mode switches.
    Switches,
    /// Time sliding on ∂Ωρ (s).
    TimeSliding,
    /// Worst per-period contraction V((k+1)T)/V(kT).
    WorstRatio,
    /// (3.3) as printed holds: 1, or 0.
    HoldsPrinted,
    /// (3.3) as the proof needs holds: 1, or 0.
    HoldsProof,
    /// Commands sent to the actuators (none for a continuous-time law).
    Updates,
    /// Commands sent per second.
    UpdateRate,
    /// IAE = ∫ |ẽ| dt.
    Iae,
    /// ISE = ∫ |ẽ|² dt.
    Ise,
    /// max |ẽ| over the last 10 % of the horizon.
    FinalError,
}

impl Metric {
    /// The summary metrics, in CSV column order (the app's choices;
    /// [`Metric::ACCEPTED`] adds the verdicts of (3.3), whose columns come
    /// between `worst_ratio` and `updates`).
    pub const ALL: [Metric; 15] = [
        Metric::FirstEntryTime,
        Metric::SettlingTime,
        Metric::ActiveFraction,
        Metric::EffortL2,
        Metric::EffortL1,
        Metric::PeakV,
        Metric::PeakOmega,
        Metric::Switches,
        Metric::TimeSliding,
        Metric::WorstRatio,
        Metric::Updates,
        Metric::UpdateRate,
        Metric::Iae,
        Metric::Ise,
        Metric::FinalError,
    ];

    /// Every `--metric` value: each numeric CSV column, in column order
    /// (the summary metrics of [`Metric::ALL`] up to `worst_ratio`, the two
    /// verdicts of (3.3) as 1 or 0, then the rest of [`Metric::ALL`]).
    pub const ACCEPTED: [Metric; 17] = {
        let mut accepted = [Metric::HoldsProof; 17];
        let mut i = 0;
        while i < Metric::ALL.len() {
            accepted[if i < 10 { i } else { i + 2 }] = Metric::ALL[i];
            i += 1;
        }
        accepted[10] = Metric::HoldsPrinted;
        accepted
    };

    /// The accepted `--metric` names, space-separated (for help texts).
    pub fn names() -> String {
        Metric::ACCEPTED.map(Metric::name).join(" ")
    }

    /// The CSV column name (also the `--metric` value).
    pub fn name(self) -> &'static str {
        match self {
            Metric::FirstEntryTime => "first_entry_time",
            Metric::SettlingTime => "settling_time",
            Metric::ActiveFraction => "active_fraction",
            Metric::EffortL2 => "effort_l2",
            Metric::EffortL1 => "effort_l1",
            Metric::PeakV => "peak_v",
            Metric::PeakOmega => "peak_omega",
            Metric::Switches => "switches",
            Metric::TimeSliding => "time_sliding",
            Metric::WorstRatio => "worst_ratio",
            Metric::HoldsPrinted => "holds_printed",
            Metric::HoldsProof => "holds_proof",
            Metric::Updates => "updates",
            Metric::UpdateRate => "update_rate",
            Metric::Iae => "iae",
            Metric::Ise => "ise",
            Metric::FinalError => "final_error",
        }
    }

    /// A label with the unit, for a colour bar.
    pub fn label(self) -> &'static str {
        match self {
            Metric::FirstEntryTime => "first entry into the set [s]",
            Metric::SettlingTime => "settling time [s]",
            Metric::ActiveFraction => "control active [fraction of time]",
            Metric::EffortL2 => "effort ∫(v²+ω²)dt [m²/s, rad²/s]",
            Metric::EffortL1 => "effort ∫(|v|+|ω|)dt [m, rad]",
            Metric::PeakV => "peak |v| [m/s]",
            Metric::PeakOmega => "peak |ω| [rad/s]",
            Metric::Switches => "mode switches",
            Metric::TimeSliding => "time sliding on ∂Ωρ [s]",
            Metric::WorstRatio => "worst V((k+1)T)/V(kT)",
            Metric::HoldsPrinted => "(3.3) as printed holds [1 yes, 0 no]",
            Metric::HoldsProof => "(3.3) as the proof needs holds [1 yes, 0 no]",
            Metric::Updates => "commands sent",
            Metric::UpdateRate => "commands sent per second [1/s]",
            Metric::Iae => "IAE ∫|e|dt [m·s]",
            Metric::Ise => "ISE ∫|e|²dt [m²·s]",
            Metric::FinalError => "final error: max |e| over the last 10 % [m]",
        }
    }

    /// Parses a `--metric` name.
    pub fn parse(text: &str) -> Result<Metric, AtlasError> {
        Metric::ACCEPTED
            .into_iter()
            .find(|m| m.name() == text)
            .ok_or_else(|| AtlasError::BadArgument {
                arg: format!("--metric {text}"),
                rule: if text == "status" {
                    format!(
                        "`status` is not a number (it is settled, entered, outside, failed or invalid; the heatmap marks failed and invalid cells whatever the metric); colour by one of {}",
                        Metric::names()
                    )
                } else {
                    format!("unknown metric; use one of {}", Metric::names())
                },
            })
    }

    /// Times and efforts (and the ratio) go on a log colour scale when
    /// their range spans decades.
    pub fn log_when_wide(self) -> bool {
        matches!(
            self,
            Metric::FirstEntryTime
                | Metric::SettlingTime
                | Metric::EffortL2
                | Metric::EffortL1
                | Metric::TimeSliding
                | Metric::WorstRatio
                | Metric::Iae
                | Metric::Ise
                | Metric::FinalError
        )
    }

    /// The metric's value in a summary (None: undefined, e.g. a settling
    /// time of a run that did not settle).
    pub fn value(self, s: &CellSummary) -> Option<f64> {
        match self {
            Metric::FirstEntryTime => s.first_entry_time,
            Metric::SettlingTime => s.settling_time,
            Metric::ActiveFraction => Some(s.active_fraction),
            Metric::EffortL2 => Some(s.effort_l2),
            Metric::EffortL1 => Some(s.effort_l1),
            Metric::PeakV => Some(s.peak_v),
            Metric::PeakOmega => Some(s.peak_omega),
            Metric::Switches => Some(s.switches as f64),
            Metric::TimeSliding => Some(s.time_sliding),
            Metric::WorstRatio => s.worst_ratio,
            Metric::HoldsPrinted => Some(f64::from(u8::from(s.holds_printed))),
            Metric::HoldsProof => Some(f64::from(u8::from(s.holds_proof))),
            Metric::Updates => s.updates.map(|n| n as f64),
            Metric::UpdateRate => s.update_rate,
            Metric::Iae => Some(s.iae),
            Metric::Ise => Some(s.ise),
            Metric::FinalError => Some(s.final_error),
        }
    }
}
