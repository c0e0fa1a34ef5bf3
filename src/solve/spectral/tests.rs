//! The spectral solver against the time path's inputs and its own identities.

use super::*;
use crate::dsp::psd::Welch;
use crate::metrics::axes::AxisDefinition;
use crate::road::spectrum::DEFAULT_WAVINESS;
use crate::road::stream::generate;
use crate::road::surface::{RoadGrid, RoadOutput};
use crate::road::Contact;

/// The footprint inputs' spatial cross-spectra against Welch estimates of generated roads:
/// the auto spectrum of a footprint-averaged track, and the FR–FL coherence.
#[test]
fn wheel_input_spectra_match_generated_footprint_inputs() {
    let params = Params::default();
    let inputs = WheelInputSpectrum::new(&params, 5, Contact::Footprint, SpatialBand::default(), DEFAULT_WAVINESS);
    // Long segments (0.003 cycles/m bins): the Welch smoothing bias of the steep n⁻² slope
    // grows as (Δn/n)², about 4 % at 0.05 cycles/m with 0.012 cycles/m bins.
    let grid = RoadGrid::covering(32_000.0, 0.02, SpatialBand::default(), DEFAULT_WAVINESS);
    let welch = Welch::new(16384, 1.0 / grid.dx_m);
    let nb = welch.n_bins();
    let (mut auto, mut cross) = (vec![0.0; nb], vec![0.0; nb]);
    let mut auto_left = vec![0.0; nb];
    let realisations = 8;
    for seed in 0..realisations {
        let tracks = generate(
            &inputs.layout,
            &grid,
            seed,
            &[0, 1].map(|track| RoadOutput::Track { track, contact: Contact::Footprint }),
            0,
        );
        auto.iter_mut().zip(welch.auto(&tracks[0])).for_each(|(a, p)| *a += p);
        auto_left.iter_mut().zip(welch.auto(&tracks[1])).for_each(|(a, p)| *a += p);
        cross.iter_mut().zip(welch.cross(&tracks[0], &tracks[1])).for_each(|(a, p)| *a += p.re);
    }
    let (mut worst_psd, mut worst_coh): (f64, f64) = (0.0, 0.0);
    let mut centre: f64 = 0.05;
    while centre < 6.0 {
        let (lo, hi) = (centre * 2f64.powf(-1.0 / 6.0), centre * 2f64.powf(1.0 / 6.0));
        let bins: Vec<usize> = (1..nb).filter(|&k| (lo..hi).contains(&welch.frequency(k))).collect();
        let sum = |v: &Vec<f64>| bins.iter().map(|&k| v[k]).sum::<f64>();
        let spatial = |k: usize| inputs.matrix(SpatialPoint::Exact(welch.frequency(k)));
        let expected: f64 = bins.iter().map(|&k| spatial(k)[0][0]).sum();
        let expected_cross: f64 = bins.iter().map(|&k| spatial(k)[0][1]).sum();
        worst_psd = worst_psd.max((sum(&auto) / realisations as f64 / expected - 1.0).abs());
        let coherence = sum(&cross) / (sum(&auto) * sum(&auto_left)).sqrt();
        worst_coh = worst_coh.max((coherence - expected_cross / expected).abs());
        centre *= 2f64.powf(1.0 / 3.0);
    }
    eprintln!("footprint input: worst PSD band error {worst_psd:.4}, worst FR–FL coherence error {worst_coh:.4}");
    // 3× what the whole-record generator measured, 0.021 and 0.0099 (fixed seeds); the
    // streamed road measures 0.032 and 0.0064.
    assert!(worst_psd < 0.062, "{worst_psd}");
    assert!(worst_coh < 0.03, "{worst_coh}");
}

/// The band parts of every linear channel add up, inside the generated band, to its
/// variance, and those of the squared channels (the paper's axes) to theirs; the bands tile
/// the range.
#[test]
fn band_powers_add_up_to_the_variances() {
    let params = Params::default();
    let band = SpatialBand::default();
    let inputs = WheelInputSpectrum::new(&params, 5, Contact::Footprint, band, DEFAULT_WAVINESS);
    let bands = sensitivity_bands(band);
    assert!(bands.windows(2).all(|w| w[0].1 == w[1].0 && w[0].0 < w[0].1));
    assert_eq!(bands.iter().filter(|b| b.1 == band.lo_cpm).count(), 1, "cut at the band's lower edge");
    let inside =
        |powers: &[f64]| -> f64 { bands.iter().zip(powers).filter(|(b, _)| b.0 >= band.lo_cpm).map(|(_, p)| p).sum() };
    let mut worst: f64 = 0.0;
    for definition in [AxisDefinition::Iso, AxisDefinition::Paper] {
        let model = TrackModel::new(&params, &inputs.layout, AxisReading { definition, tilt_gravity: true });
        let r = SpeedResponse::new(&model, &inputs, Arc::new(SpeedGrid::new(band, 25.0)), &[]);
        let linear = [
            (simulated_index(IsoAxis::SeatZ), Some(Weighting::Wk)),
            (simulated_index(IsoAxis::SeatRy), Some(Weighting::We)),
            (CH_FIRST_SEGMENT + 2, None),
        ];
        let fore_aft =
            (definition == AxisDefinition::Iso).then_some((simulated_index(IsoAxis::BackX), Some(Weighting::Wc)));
        for (channel, weighting) in linear.into_iter().chain(fore_aft) {
            let powers = r.band_powers(&[&[(channel, weighting, 1.0)]], &bands).remove(0);
            worst = worst.max((inside(&powers) / r.variance(channel, weighting) - 1.0).abs());
            assert!(powers.iter().sum::<f64>() > inside(&powers), "{definition}: energy below the band");
        }
        if definition == AxisDefinition::Paper {
            let requests = [(0, Weighting::Wd), (1, Weighting::Wk)];
            for (powers, (which, w)) in r.squared_band_powers(&requests, &bands).iter().zip(requests) {
                worst = worst.max((powers.iter().sum::<f64>() / r.squared_variance(which, w) - 1.0).abs());
            }
        }
    }
    eprintln!("band parts against the variances: worst relative difference {worst:.2e}");
    assert!(worst < 1e-9, "{worst}");
}

/// ISO's axes on the spectral path read the rigid body at its interfaces: the PSD of the seat
/// pan's z, the backrest's x, the floor's y and the seat's rx and ry against the body's
/// frequency response solved directly ((K − ω²M + iωC)X = (Kq + iωCq)Q, not the poles),
/// combined by the seat geometry: z + x·α − y·β, −z·α̈ + g·α, z·β̈ − g·β, β̈ and α̈.
#[test]
fn iso_axes_are_the_body_at_the_seat_backrest_and_floor() {
    let params = Params::default();
    let band = SpatialBand::default();
    let inputs = WheelInputSpectrum::new(&params, 5, Contact::Footprint, band, DEFAULT_WAVINESS);
    let model = TrackModel::new(&params, &inputs.layout, AxisReading::default());
    let speed = 22.0;
    let grid = Arc::new(SpeedGrid::new(band, speed));
    let r = SpeedResponse::new(&model, &inputs, grid.clone(), &[]);
    let linear = crate::model::LinearModel::full(&params);
    let (sprung, pitch, roll) =
        (linear.dof("sprung_z").unwrap(), linear.dof("pitch").unwrap(), linear.dof("roll").unwrap());
    let seat = &params.seat;
    let g0 = crate::model::statics::STANDARD_GRAVITY_M_S2;
    let nt = inputs.n_tracks();
    let mut worst: f64 = 0.0;
    for k in (0..grid.log_hz.len()).step_by(97) {
        let f = grid.log_hz[k];
        let w = 2.0 * std::f64::consts::PI * f;
        let h = linear.displacement_response(f);
        let lead = C64::from_polar(1.0, w * params.vehicle.wheelbase() / speed);
        // Acceleration response of a DOF combination per track (DOF accelerations −ω²X).
        let track_row = |combo: &dyn Fn(usize) -> C64| -> TrackRow {
            let mut row = [C64::new(0.0, 0.0); N_WHEEL];
            for wheel in 0..N_WHEEL {
                let delayed = if wheel < 2 { lead } else { C64::new(1.0, 0.0) };
                row[model.wheel_track[wheel]] += combo(wheel) * delayed;
            }
            row
        };
        let a = |dof: usize, wheel: usize| -w * w * h[(dof, wheel)];
        let x = |dof: usize, wheel: usize| h[(dof, wheel)];
        let back_z = seat.h_s + seat.backrest_z;
        let feet_z = seat.h_s + seat.feet_z;
        let cases: [(IsoAxis, &dyn Fn(usize) -> C64); 5] = [
            (IsoAxis::SeatZ, &|wh| a(sprung, wh) + seat.g * a(pitch, wh) - seat.h * a(roll, wh)),
            (IsoAxis::BackX, &|wh| -back_z * a(pitch, wh) + g0 * x(pitch, wh)),
            (IsoAxis::FeetY, &|wh| feet_z * a(roll, wh) - g0 * x(roll, wh)),
            (IsoAxis::SeatRx, &|wh| a(roll, wh)),
            (IsoAxis::SeatRy, &|wh| a(pitch, wh)),
        ];
        let spatial = inputs.matrix(SpatialPoint::Grid(k));
        for (axis, combo) in cases {
            let expected = quadratic_form(&track_row(combo), &spatial, nt) / speed;
            let got = r.log_grid[k].psd[simulated_index(axis)];
            let err = (got / expected - 1.0).abs();
            worst = worst.max(err);
            assert!(err < 1e-6, "{axis} at {f:.3} Hz: spectral {got:e}, direct {expected:e}");
        }
    }
    eprintln!("ISO axes on the spectral path against the direct frequency response: worst {worst:.2e}");
}

/// A narrow-band u with PSD at f0 gives g·u² a line at 2f0 of power g²σ⁴/2 and the same
/// spread as u; total power of g·u² minus its mean is 2g²σ⁴.
#[test]
fn squared_gaussian_channel_has_variance_2_g2_sigma4() {
    let df = 0.01;
    let n = 4000;
    let s_u: Vec<f64> = (0..n)
        .map(|k| {
            let f = k as f64 * df;
            (-((f - 5.0) / 0.5).powi(2)).exp()
        })
        .collect();
    let sigma2: f64 = s_u.iter().sum::<f64>() * df;
    // The second channel, a quarter of the first, checks that the packed pair separates.
    let quarter: Vec<f64> = s_u.iter().map(|x| 0.25 * x).collect();
    let [sx, sy] = squared_channel_psds(&two_sided_spectra([&s_u, &quarter]), n, df, [0.3, 0.6]);
    let var: f64 = sx.iter().sum::<f64>() * df;
    let want = 2.0 * 0.09 * sigma2 * sigma2;
    assert!((var / want - 1.0).abs() < 0.01, "{var} vs {want}");
    let var_y: f64 = sy.iter().sum::<f64>() * df;
    let want_y = 2.0 * 0.36 * (0.25 * sigma2).powi(2);
    assert!((var_y / want_y - 1.0).abs() < 0.01, "{var_y} vs {want_y}");
}

/// The spectral path's seat pan over floor, PSD by PSD, is the transmissibility of the seat on a
/// platform with the driver on it, solved directly on that separate 12-DOF model: in the car
/// the frame and the driver hang from the mount alone. Its SEAT value is the weighted mean of
/// that transmissibility over the floor's spectrum.
#[test]
fn suspension_seat_over_floor_is_the_platform_transmissibility() {
    let mut params = Params::default();
    params.seat.kind = crate::model::seat::SeatKind::Suspension;
    let band = SpatialBand::default();
    let inputs = WheelInputSpectrum::new(&params, 5, Contact::Footprint, band, DEFAULT_WAVINESS);
    let model = TrackModel::new(&params, &inputs.layout, AxisReading::default());
    let grid = Arc::new(SpeedGrid::new(band, 70.0 / 3.6));
    let r = SpeedResponse::new(&model, &inputs, grid.clone(), &[]);
    let seat = simulated_index(IsoAxis::SeatZ);
    let transmissibility = crate::model::response::seat_transmissibility(&params, &grid.log_hz);
    // The pole sums carry ~10⁻⁹ of their largest entry: where the seat isolates 40× and more
    // (above 40 Hz, with the road's input falling as f⁻²) the ratio keeps fewer digits.
    let (mut worst_low, mut worst): (f64, f64) = (0.0, 0.0);
    for (k, t) in transmissibility.iter().enumerate() {
        let psd = &r.log_grid[k].psd;
        let err = ((psd[seat] / psd[CH_FLOOR_Z]).sqrt() / t - 1.0).abs();
        worst = worst.max(err);
        if grid.log_hz[k] <= 40.0 {
            worst_low = worst_low.max(err);
        }
    }
    eprintln!("seat over floor against the platform transmissibility: worst {worst_low:.2e} to 40 Hz, {worst:.2e} to {:.0} Hz", grid.log_hz.last().unwrap());
    assert!(worst_low < 1e-7 && worst < 1e-5, "{worst_low} {worst}");
    let weighted = |t: &dyn Fn(usize) -> f64| {
        let w = grid.log_weight(Weighting::Wk);
        grid.log_rule.integrate(|k| w[k] * r.log_grid[k].psd[CH_FLOOR_Z] * t(k))
    };
    let seat_factor = (weighted(&|k| transmissibility[k].powi(2)) / weighted(&|_| 1.0)).sqrt();
    let spectral = (r.variance(seat, Some(Weighting::Wk)) / r.variance(CH_FLOOR_Z, Some(Weighting::Wk))).sqrt();
    assert!((seat_factor / spectral - 1.0).abs() < 1e-7, "{seat_factor} vs {spectral}");
    assert!(spectral < 0.8, "the seat isolates at 70 km/h: {spectral}");
}
