//! The metrics of one ride, whichever path computed them (time domain or spectral).

use serde::Serialize;

use super::axes::AxisDefinition;
use super::comfort::{ovtv, point_vibration_total_values, ComfortLevel, IsoAxis, MeasurementPoint};
use super::dose::DoseValues;
use super::exposure::DailyExposure;
use super::holding::RoadHolding;
use super::organs::OrganExposure;
use super::seat::SeatRide;
use super::sickness::{msi_pct, MsdvTotal, FORE_AFT_AXIS};
use super::spine::SpinalDose;

/// The ISO axes the paper's mapping simulates (all but seat rz), in this order.
pub const SIMULATED_AXES: [IsoAxis; N_AXIS] = [
    IsoAxis::SeatX,
    IsoAxis::SeatY,
    IsoAxis::SeatZ,
    IsoAxis::SeatRx,
    IsoAxis::SeatRy,
    IsoAxis::BackX,
    IsoAxis::BackY,
    IsoAxis::BackZ,
    IsoAxis::FeetX,
    IsoAxis::FeetY,
    IsoAxis::FeetZ,
];
/// The simulated ISO axes: seat x, y, z, rx, ry, backrest x, y, z and feet x, y, z.
pub const N_AXIS: usize = 11;

/// The place of a simulated axis in [`SIMULATED_AXES`] (seat rz is not simulated).
pub fn simulated_index(axis: IsoAxis) -> usize {
    SIMULATED_AXES.iter().position(|&a| a == axis).expect("a simulated axis")
}
/// The Wf channels: the paper's five (seat z, back z, feet z, rx, ry), then seat fore-aft.
pub const SICKNESS_AXES: [IsoAxis; N_SICK] =
    [IsoAxis::SeatZ, IsoAxis::BackZ, IsoAxis::FeetZ, IsoAxis::SeatRx, IsoAxis::SeatRy, FORE_AFT_AXIS];
/// Channels of the motion-sickness (Wf) dose.
pub const N_SICK: usize = 6;
/// MSDV and MSI after `t_s` seconds of riding: the total's (the paper's) and the seat's
/// vertical axis's (ISO's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub(crate) struct DosePoint {
    pub(crate) t_s: f64,
    pub(crate) msdv_m_s15: f64,
    pub(crate) msi_pct: f64,
    pub(crate) msdv_seat_z_m_s15: f64,
    pub(crate) msi_iso_pct: f64,
}

impl DosePoint {
    pub(crate) fn new(t_s: f64, msdv_m_s15: f64, msdv_seat_z_m_s15: f64) -> Self {
        DosePoint {
            t_s,
            msdv_m_s15,
            msi_pct: msi_pct(msdv_m_s15),
            msdv_seat_z_m_s15,
            msi_iso_pct: msi_pct(msdv_seat_z_m_s15),
        }
    }
}

/// Everything one ride is evaluated to.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RideMetrics {
    /// The axes' definition the values are read by (it names their units).
    pub(crate) axes: AxisDefinition,
    /// Measured riding time (s).
    pub(crate) measured_s: f64,
    /// Dose values of each weighted axis (m/s²; VDV m/s^1.75); MTVV and crest factor are
    /// NaN where a path cannot give them (spectral).
    pub(crate) axis: Vec<(IsoAxis, DoseValues)>,
    /// Point vibration total values (m/s²) of the points the axes cover.
    pub(crate) point_vtv_m_s2: Vec<(MeasurementPoint, f64)>,
    pub(crate) ovtv_m_s2: f64,
    pub(crate) comfort_level: ComfortLevel,
    /// MSDV of each Wf channel (m/s^1.5), in [`SICKNESS_AXES`] order.
    pub(crate) msdv_axis: Vec<(IsoAxis, f64)>,
    /// The total over the channels [`MsdvTotal`] includes.
    pub(crate) msdv_m_s15: f64,
    /// The paper's MSI: K_m times the total.
    pub(crate) msi_pct: f64,
    /// ISO 2631-1's MSI: K_m times the seat's vertical MSDV.
    pub(crate) msi_iso_pct: f64,
    /// RMS of each segment's vertical acceleration (m/s²).
    pub(crate) segment_rms_m_s2: Vec<f64>,
    pub(crate) organs: Vec<OrganExposure>,
    /// MSDV and MSI at the checkpoints and at the end of the ride.
    pub(crate) dose: Vec<DosePoint>,
    /// ISO 2631-5 spinal dose of the seat's vertical acceleration (NaN where a path cannot
    /// give it: spectral).
    pub spinal: SpinalDose,
    /// Tyre loads and suspension travel (none for measured signals).
    pub holding: Option<RoadHolding>,
    /// The seat's SEAT value and travel (none for measured signals).
    pub seat: Option<SeatRide>,
    /// The segments' acceleration PSDs, kept when `[output] spectra = true`.
    #[serde(skip)]
    pub(crate) spectra: Option<SegmentSpectra>,
}

/// The acceleration PSD of every driver segment from 0 Hz to the top organ band.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SegmentSpectra {
    /// Bin spacing (Hz): bin k is at k · resolution.
    pub(crate) resolution_hz: f64,
    /// `[segment][bin]` (m²/s⁴/Hz), segments in [`crate::model::params::SEGMENTS`] order.
    pub(crate) psd_m2_s4_hz: Vec<Vec<f64>>,
}

impl RideMetrics {
    /// Assemble the totals (OVTV, comfort level, MSDV, MSI) from the per-axis values.
    pub(crate) fn from_parts(
        measured_s: f64,
        axis: Vec<(IsoAxis, DoseValues)>,
        msdv_axis: Vec<(IsoAxis, f64)>,
        msdv_total: MsdvTotal,
        segment_rms_m_s2: Vec<f64>,
        organs: Vec<OrganExposure>,
        dose: Vec<DosePoint>,
    ) -> Self {
        let weighted: Vec<(IsoAxis, f64)> = axis.iter().map(|(a, d)| (*a, d.rms)).collect();
        let ovtv_m_s2 = ovtv(&weighted);
        let point_vtv_m_s2 = point_vibration_total_values(&weighted);
        let msdv_m_s15 = msdv_total.of(msdv_axis.iter().copied());
        let msdv_seat_z = msdv_axis.iter().find(|(a, _)| *a == IsoAxis::SeatZ).map_or(f64::NAN, |(_, m)| *m);
        RideMetrics {
            axes: msdv_total.axes,
            measured_s,
            axis,
            point_vtv_m_s2,
            ovtv_m_s2,
            comfort_level: ComfortLevel::of(ovtv_m_s2),
            msdv_axis,
            msdv_m_s15,
            msi_pct: msi_pct(msdv_m_s15),
            msi_iso_pct: msi_pct(msdv_seat_z),
            segment_rms_m_s2,
            organs,
            dose,
            spinal: SpinalDose::NONE,
            holding: None,
            seat: None,
            spectra: None,
        }
    }

    pub(crate) fn axis_dose(&self, axis: IsoAxis) -> Option<&DoseValues> {
        self.axis.iter().find(|(a, _)| *a == axis).map(|(_, d)| d)
    }

    /// The daily exposure of a working day spent on this ride (seat x, y, z).
    pub(crate) fn daily_exposure(&self) -> DailyExposure {
        let seat = [IsoAxis::SeatX, IsoAxis::SeatY, IsoAxis::SeatZ];
        let of = |f: fn(&DoseValues) -> f64| seat.map(|a| self.axis_dose(a).map_or(f64::NAN, f));
        DailyExposure::of(of(|d| d.rms), of(|d| d.vdv), self.measured_s)
    }

    /// Every metric by name (the names of [`metric_name`]), in a fixed order: the ride values,
    /// the per-axis and per-channel doses, segment RMS, every checkpoint, the organ bands.
    pub fn named_values(&self) -> Vec<(String, f64)> {
        let mut out = vec![
            (metric_name::OVTV.to_string(), self.ovtv_m_s2),
            (metric_name::MSDV.to_string(), self.msdv_m_s15),
            (metric_name::MSI.to_string(), self.msi_pct),
            (metric_name::MSI_ISO.to_string(), self.msi_iso_pct),
        ];
        for (axis, d) in &self.axis {
            out.push((metric_name::aw(*axis, self.axes), d.rms));
        }
        if let Some(d) = self.axis_dose(IsoAxis::SeatZ) {
            out.push(("vdv_seat_z_m_s175".into(), d.vdv));
            out.push(("mtvv_seat_z_m_s2".into(), d.mtvv));
            out.push(("crest_factor_seat_z".into(), d.crest_factor));
        }
        for axis in [IsoAxis::SeatX, IsoAxis::SeatY] {
            if let Some(d) = self.axis_dose(axis) {
                out.push((format!("vdv_{}_m_s175", axis.name()), d.vdv));
            }
        }
        out.push(("dz_m_s2".into(), self.spinal.dz_m_s2));
        out.push(("dzd_8h_m_s2".into(), self.spinal.dzd_8h_m_s2));
        out.push(("sd_mpa".into(), self.spinal.sd_mpa));
        out.push(("spine_r_factor".into(), self.spinal.r_factor));
        out.push(("spine_injury_probability".into(), self.spinal.injury_probability));
        for (axis, v) in &self.msdv_axis {
            out.push((metric_name::msdv(*axis, self.axes), *v));
        }
        out.extend(RoadHolding::named(self.holding.as_ref()));
        out.extend(SeatRide::named(self.seat.as_ref()));
        for (j, v) in self.segment_rms_m_s2.iter().enumerate() {
            out.push((metric_name::segment_rms(j), *v));
        }
        // Every checkpoint along the ride, under one name each (the worst over all counts).
        for d in &self.dose {
            out.push(("dose_t_s".into(), d.t_s));
            out.push(("dose_msdv_m_s15".into(), d.msdv_m_s15));
        }
        for o in &self.organs {
            out.push((metric_name::organ_peak_psd(&o.organ), o.peak_psd_m2_s4_hz));
            out.push((metric_name::organ_band_power(&o.organ), o.band_power_m2_s4));
            out.push((format!("organ_{}_peak_freq_hz", o.organ), o.peak_freq_hz));
        }
        out
    }
}

/// The names metrics go by in `validate` and the spectral spread (units in the name).
pub mod metric_name {
    use super::{AxisDefinition, IsoAxis};
    use crate::model::params::SEGMENTS;

    /// The overall vibration total value.
    pub const OVTV: &str = "ovtv_m_s2";
    /// The total motion sickness dose value.
    pub const MSDV: &str = "msdv_m_s15";
    /// The paper's MSI (of the total MSDV).
    pub const MSI: &str = "msi_pct";
    /// ISO 2631-1's MSI (of the seat's vertical MSDV).
    pub const MSI_ISO: &str = "msi_iso_pct";

    /// Weighted RMS of an axis read as `axes` defines it (ISO's rotations in rad/s²).
    pub fn aw(axis: IsoAxis, axes: AxisDefinition) -> String {
        format!("aw_{}_{}", axis.name(), axes.unit(axis))
    }

    /// MSDV of one Wf channel; the fore-aft one is `msdv_x_m_s15`, the name its users know
    /// it by (there is one fore-aft channel, not one per point); ISO's rotations rad/s^1.5.
    pub(crate) fn msdv(axis: IsoAxis, axes: AxisDefinition) -> String {
        if axis == super::FORE_AFT_AXIS {
            return "msdv_x_m_s15".into();
        }
        let unit = axes.unit(axis).replace("_s2", "_s15");
        format!("msdv_{}_{unit}", axis.name())
    }

    /// Unweighted RMS of segment `j` (of [`SEGMENTS`]).
    pub(crate) fn segment_rms(j: usize) -> String {
        format!("segment_rms_{}_m_s2", SEGMENTS[j])
    }

    /// ∫ PSD over an organ's band.
    pub(crate) fn organ_band_power(organ: &str) -> String {
        format!("organ_{organ}_band_power_m2_s4")
    }

    /// The PSD peak inside an organ's band.
    pub(crate) fn organ_peak_psd(organ: &str) -> String {
        format!("organ_{organ}_peak_psd_m2_s4_hz")
    }
}
