//! The one check that the plant's and the controller's counts add up.

use serde::{Deserialize, Serialize};

use bridge::summary::{ControllerSummary, PlantSummary, VizSummary, sum_counts};

/// How the plant's and the controller's counts add up: every sample and every command is
/// accounted for when all four identities hold:
/// `cycles = on_time + deadline_misses`, `commands_received = on_time + late + rejected + duplicate`,
/// `samples_sent + withheld = controller received + lost + before_join`, `commands_sent = plant
/// received + lost`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Accounting {
    /// Samples the plant sent.
    pub samples_sent: u64,
    /// Samples the controller received.
    pub samples_received: u64,
    /// Samples lost on the way: the controller's gaps, less the samples an injected stall
    /// withheld.
    pub samples_lost: u64,
    /// Samples an injected input stall withheld (the controller saw them as gaps).
    #[serde(default)]
    pub samples_withheld: u64,
    /// Samples sent before the controller joined.
    pub samples_before_join: u64,
    /// Samples the controller received and did not answer: a newer one was already waiting (it
    /// answers the newest), or the run ended first.
    #[serde(default)]
    pub samples_skipped: u64,
    /// Commands the controller sent.
    pub commands_sent: u64,
    /// Commands the plant received.
    pub commands_received: u64,
    /// Commands lost on the way (gaps).
    pub commands_lost: u64,
    /// Whether every identity holds ([`Accounting::imbalances`] is empty).
    pub accounted: bool,
}

/// One accounting identity that does not hold: `left` should equal `right`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Imbalance {
    /// The identity, in words.
    pub identity: &'static str,
    /// Its left side.
    pub left: u64,
    /// Its right side (summed without overflow).
    pub right: u128,
}

impl std::fmt::Display for Imbalance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {} != {}", self.identity, self.left, self.right)
    }
}

impl Accounting {
    /// The counts of one run's two sides, checked.
    pub fn of(p: &PlantSummary, c: &ControllerSummary) -> Self {
        Self {
            samples_sent: p.samples_sent,
            samples_received: c.samples_received,
            samples_lost: c.samples_lost.saturating_sub(p.samples_withheld),
            samples_withheld: p.samples_withheld,
            samples_before_join: c.samples_before_join,
            samples_skipped: c.samples_skipped,
            commands_sent: c.commands_sent,
            commands_received: p.commands_received,
            commands_lost: p.lost_commands,
            accounted: Self::imbalances(p, c).is_empty(),
        }
    }

    /// The plant's side alone, where the controller wrote no summary (a user's controller may
    /// not): the controller's counts are 0 and `accounted` says whether the plant's own two
    /// identities hold.
    pub fn plant_only(p: &PlantSummary) -> Self {
        Self {
            samples_sent: p.samples_sent,
            samples_received: 0,
            samples_lost: 0,
            samples_withheld: p.samples_withheld,
            samples_before_join: 0,
            samples_skipped: 0,
            commands_sent: 0,
            commands_received: p.commands_received,
            commands_lost: p.lost_commands,
            accounted: Self::plant_imbalances(p).is_empty(),
        }
    }

    /// The plant's own identities that do not hold (ticks, and received commands).
    pub fn plant_imbalances(p: &PlantSummary) -> Vec<Imbalance> {
        [
            ("cycles = on time + deadline misses", p.cycles, sum_counts(&[p.on_time_commands, p.deadline_misses])),
            (
                "commands received = on time + late + rejected + duplicate",
                p.commands_received,
                sum_counts(&[p.on_time_commands, p.late_commands, p.rejected_commands, p.duplicate_commands]),
            ),
        ]
        .into_iter()
        .filter(|(_, left, right)| u128::from(*left) != *right)
        .map(|(identity, left, right)| Imbalance { identity, left, right })
        .collect()
    }

    /// Every identity between the two sides (and the plant's own) that does not hold.
    pub fn imbalances(p: &PlantSummary, c: &ControllerSummary) -> Vec<Imbalance> {
        let mut out = Self::plant_imbalances(p);
        for (identity, left, right) in [
            (
                "samples sent + withheld = controller received + lost + before join",
                p.samples_sent.saturating_add(p.samples_withheld),
                sum_counts(&[c.samples_received, c.samples_lost, c.samples_before_join]),
            ),
            (
                "commands sent = plant received + lost",
                c.commands_sent,
                sum_counts(&[p.commands_received, p.lost_commands]),
            ),
        ] {
            if u128::from(left) != right {
                out.push(Imbalance { identity, left, right });
            }
        }
        out.extend(Self::controller_imbalances(c));
        out
    }

    /// viz's identity against the plant's run it watched from the start, if it does not hold:
    /// every sample sent reached it, was lost on its way or came before it joined (a duplicate
    /// is counted among those received as well).
    pub fn viz_imbalances(p: &PlantSummary, v: &VizSummary) -> Vec<Imbalance> {
        let right = sum_counts(&[v.samples_received, v.samples_lost, v.samples_before_join]);
        let left = p.samples_sent.saturating_add(p.samples_withheld).saturating_add(v.samples_duplicate);
        (u128::from(left) != right)
            .then_some(Imbalance {
                identity: "samples sent + withheld + viz duplicate = viz received + lost + before join",
                left,
                right,
            })
            .into_iter()
            .collect()
    }

    /// The controller's own identity, if it does not hold (every sample received was answered,
    /// skipped for a newer one, or a duplicate).
    pub fn controller_imbalances(c: &ControllerSummary) -> Vec<Imbalance> {
        let right = sum_counts(&[c.commands_sent, c.samples_skipped, c.samples_duplicate]);
        (u128::from(c.samples_received) != right)
            .then_some(Imbalance {
                identity: "controller received = commands sent + skipped + duplicate",
                left: c.samples_received,
                right,
            })
            .into_iter()
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accounting_names_the_identity_that_fails() {
        let p = PlantSummary {
            cycles: 10,
            samples_sent: 10,
            on_time_commands: 9,
            deadline_misses: 1,
            commands_received: 9,
            ..PlantSummary::default()
        };
        let c = ControllerSummary {
            samples_received: 10,
            commands_sent: 9,
            samples_skipped: 1,
            ..ControllerSummary::default()
        };
        assert!(Accounting::of(&p, &c).accounted);
        let unanswered = ControllerSummary { samples_skipped: 0, ..c.clone() };
        let broken = Accounting::controller_imbalances(&unanswered);
        assert!(broken.len() == 1 && broken[0].to_string().starts_with("controller received"), "{broken:?}");
        let lossy = ControllerSummary { commands_sent: 10, samples_skipped: 0, ..c.clone() };
        let broken = Accounting::imbalances(&p, &lossy);
        assert_eq!(broken.len(), 1);
        assert!(broken[0].to_string().starts_with("commands sent"), "{}", broken[0]);
        assert!(!Accounting::of(&p, &lossy).accounted);
        let huge = PlantSummary { on_time_commands: u64::MAX, deadline_misses: u64::MAX, ..p };
        assert_eq!(Accounting::plant_imbalances(&huge).len(), 2, "sums do not overflow");
    }
}
