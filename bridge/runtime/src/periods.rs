//! The excitation periods the plant records (`periods.csv`), written and read as CSV.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::files::{self, FileError};

/// One period of the excitation (between upward zero crossings of x), a row of `periods.csv`.
/// The counts are of the period's ticks (and of the commands refused while they ran).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PeriodRecord {
    /// Simulated time at the end of the period, s.
    pub end_s: f64,
    /// 1 / the period's length, Hz.
    pub freq_hz: f64,
    /// Amplitude of the net force's fundamental over the period, N.
    pub force_fundamental_n: f64,
    /// RMS of the net force about its mean over the period, N.
    pub force_rms_n: f64,
    /// Mean applied torque over the period, N·m.
    pub torque_mean_nm: f64,
    /// Amplitude of the applied torque's fundamental over the period, N·m.
    pub torque_amplitude_nm: f64,
    /// The excitation's displacement amplitude at the period's end, mm.
    pub amplitude_mm: f64,
    /// RMS of the applied torque (about zero, the mean included) over the period, N·m.
    pub torque_rms_nm: f64,
    /// The largest |applied torque| of the period, N·m.
    pub torque_peak_nm: f64,
    /// Ticks in the safe state.
    pub safe_ticks: u64,
    /// Ticks whose answer missed its deadline.
    pub missed_ticks: u64,
    /// Commands refused (a wrong flag, a torque not finite or beyond the limit).
    pub rejected_commands: u64,
    /// Ticks outside the model's envelope.
    pub envelope_ticks: u64,
    /// Ticks the period held (fewer than its length in ticks where the plant's process stalled).
    pub ticks: u64,
}

/// Columns of `periods.csv`.
const COLUMNS: usize = 14;

impl PeriodRecord {
    /// The file's name in a run folder.
    pub const FILE: &'static str = "periods.csv";
    /// Its header line: the field names, in order.
    pub const HEADER: &'static str = "end_s,freq_hz,force_fundamental_n,force_rms_n,torque_mean_nm,torque_amplitude_nm,\
        amplitude_mm,torque_rms_nm,torque_peak_nm,safe_ticks,missed_ticks,rejected_commands,envelope_ticks,ticks";
    /// The largest file read, bytes (the plant logs at most 2^20 periods of under 400 bytes).
    pub const MAX_BYTES: u64 = 400 << 20;

    fn fields(&self) -> [f64; COLUMNS] {
        [
            self.end_s,
            self.freq_hz,
            self.force_fundamental_n,
            self.force_rms_n,
            self.torque_mean_nm,
            self.torque_amplitude_nm,
            self.amplitude_mm,
            self.torque_rms_nm,
            self.torque_peak_nm,
            self.safe_ticks as f64,
            self.missed_ticks as f64,
            self.rejected_commands as f64,
            self.envelope_ticks as f64,
            self.ticks as f64,
        ]
    }

    /// Writes records as CSV with [`Self::HEADER`], whole.
    pub fn write_csv(path: &Path, records: &[Self]) -> Result<(), FileError> {
        let mut text = String::with_capacity(128 * (records.len() + 1));
        text.push_str(Self::HEADER);
        text.push('\n');
        for r in records {
            let row: Vec<String> = r.fields().iter().map(f64::to_string).collect();
            text.push_str(&row.join(","));
            text.push('\n');
        }
        files::write_atomic(path, text.as_bytes())
    }

    /// Reads what [`Self::write_csv`] wrote; a wrong header or a bad number is an error naming
    /// its line, never a silently dropped row.
    pub fn read_csv(path: &Path) -> Result<Vec<Self>, FileError> {
        let text = files::read_capped(path, Self::MAX_BYTES)?;
        let mut lines = text.lines();
        if lines.next() != Some(Self::HEADER) {
            return Err(FileError::parse(path, format!("line 1 is not the header `{}`", Self::HEADER)));
        }
        lines
            .enumerate()
            .map(|(i, line)| Self::parse_row(line).map_err(|e| FileError::parse(path, format!("line {}: {e}", i + 2))))
            .collect()
    }

    fn parse_row(line: &str) -> Result<Self, String> {
        let mut v = [0.0; COLUMNS];
        let mut cols = line.split(',');
        for slot in &mut v {
            let col = cols.next().ok_or("too few columns")?;
            *slot = col.parse().map_err(|_| format!("`{col}` is not a number"))?;
        }
        if cols.next().is_some() {
            return Err("too many columns".into());
        }
        let count = |x: f64| {
            if x >= 0.0 && x.fract() == 0.0 && x < 2f64.powi(53) {
                Ok(x as u64)
            } else {
                Err(format!("`{x}` is not a count"))
            }
        };
        Ok(Self {
            end_s: v[0],
            freq_hz: v[1],
            force_fundamental_n: v[2],
            force_rms_n: v[3],
            torque_mean_nm: v[4],
            torque_amplitude_nm: v[5],
            amplitude_mm: v[6],
            torque_rms_nm: v[7],
            torque_peak_nm: v[8],
            safe_ticks: count(v[9])?,
            missed_ticks: count(v[10])?,
            rejected_commands: count(v[11])?,
            envelope_ticks: count(v[12])?,
            ticks: count(v[13])?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periods_round_trip_and_a_bad_row_is_an_error() {
        let dir = std::env::temp_dir().join(format!("bridge-periods-{}", std::process::id()));
        let path = dir.join(PeriodRecord::FILE);
        let r = PeriodRecord {
            end_s: 0.05,
            freq_hz: 20.0,
            force_fundamental_n: 1e-3,
            force_rms_n: 12.5,
            torque_mean_nm: 1.0,
            torque_amplitude_nm: 0.575,
            amplitude_mm: 0.18,
            torque_rms_nm: 1.2,
            torque_peak_nm: 1.9,
            safe_ticks: 3,
            missed_ticks: 4,
            rejected_commands: 1,
            envelope_ticks: 0,
            ticks: 500,
        };
        PeriodRecord::write_csv(&path, &[r, r]).unwrap();
        assert_eq!(PeriodRecord::read_csv(&path).unwrap(), vec![r, r]);
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, text.replacen("20", "x", 1)).unwrap();
        let err = PeriodRecord::read_csv(&path).unwrap_err();
        let cause = std::error::Error::source(&err).map(ToString::to_string).unwrap_or_default();
        assert!(cause.contains("line 2") && cause.contains("`x`"), "{err}: {cause}");
        std::fs::write(&path, text.replacen(",3,4,", ",3.5,4,", 1)).unwrap();
        let err = PeriodRecord::read_csv(&path).unwrap_err();
        let cause = std::error::Error::source(&err).map(ToString::to_string).unwrap_or_default();
        assert!(cause.contains("`3.5` is not a count"), "{err}: {cause}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
