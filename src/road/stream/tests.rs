//! The streamed road against its seed, its thread count, its carried noise, its class line
//! and coherence, and the full-grid design it stands for.

use super::block::*;
use super::design::*;
use super::plans::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

use crate::dsp::psd::Welch;
use crate::model::Params;
use crate::road::spectrum::DEFAULT_WAVINESS;
use crate::road::spectrum::{displacement_psd, lateral_coherence, SpatialBand, REFERENCE_GD_N0_M3};
use crate::road::surface::{along_track_average, Contact, RoadGrid, RoadOutput, SurfaceLayout};

fn layout() -> SurfaceLayout {
    SurfaceLayout::new(&Params::default(), 5)
}

fn design(outputs: &[RoadOutput], ratio: usize) -> StreamDesign {
    design_on(&layout(), 0.02, outputs, ratio)
}

fn design_on(layout: &SurfaceLayout, dx_m: f64, outputs: &[RoadOutput], ratio: usize) -> StreamDesign {
    StreamDesign::with_block_ratio(layout, dx_m, SpatialBand::default(), DEFAULT_WAVINESS, outputs, ratio)
}

const FOOTPRINT: [RoadOutput; 2] = [
    RoadOutput::Track { track: 0, contact: Contact::Footprint },
    RoadOutput::Track { track: 1, contact: Contact::Footprint },
];

#[test]
fn a_road_depends_on_its_seed_not_on_how_it_is_read() {
    assert_read_alike(&layout(), 0.02);
}

#[test]
fn a_road_on_the_coarse_noise_grid_does_not_depend_on_where_its_blocks_start() {
    // A 0.13 m patch on 1 cm samples: margins of 9 samples, so blocks start off the 4 cm
    // noise grid, by amounts that differ between block lengths.
    let mut layout = layout();
    layout.patch_length_m = 0.13;
    let d = design_on(&layout, 0.01, &FOOTPRINT, BLOCK_DESIGN_RATIO);
    assert_eq!((d.plans.decimation, d.geometry.margin % 4), (4, 1));
    assert_read_alike(&layout, 0.01);
}

/// Road 3 on `layout` at `dx_m` read across a block boundary and inside one block, and
/// made of blocks twice as long.
fn assert_read_alike(layout: &SurfaceLayout, dx_m: f64) {
    let design = |ratio: usize| design_on(layout, dx_m, &FOOTPRINT, ratio);
    let d = design(BLOCK_DESIGN_RATIO);
    let s = d.block_len() as u64;
    // One read across a block boundary against the same samples read inside a longer one.
    let long = d.samples(3, 0, 2 * s as usize + 10);
    let part = d.samples(3, s as i64 - 100, 300);
    for (a, b) in long.iter().zip(&part) {
        assert_eq!(&a[(s - 100) as usize..(s + 200) as usize], &b[..]);
    }
    // Blocks twice as long: the same filter on the same noise, equal up to round-off.
    let other = design(2 * BLOCK_DESIGN_RATIO);
    let wide = other.samples(3, 0, 2 * s as usize + 10);
    let scale = long[0].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let worst =
        long.iter().zip(&wide).flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs())).fold(0.0, f64::max);
    assert!(worst < 1e-12 * scale, "block-size difference {worst:e} of {scale:e}");
    assert_ne!(d.samples(4, 0, 100), d.samples(3, 0, 100));
}

#[test]
fn a_block_is_the_same_on_any_number_of_threads() {
    let d = design(&FOOTPRINT, BLOCK_DESIGN_RATIO);
    assert_eq!(d.noise_lines, [0, 1, 2, 3]);
    let alone = d.block_on(5, 1, 1, true);
    for workers in [2, 3, 16] {
        assert!(d.block_on(5, 1, workers, true) == alone, "{workers} threads change the road's bits");
    }
}

#[test]
fn road_samples_are_the_road_grid_inverse_of_the_delayed_noise_spectrum() {
    // Against one inverse at the block's full length of the spectrum zero-padded and
    // delayed by `shift` road samples (sin_cos per bin), for every shift on the noise grid.
    let d = design_on(&layout(), 0.01, &FOOTPRINT, BLOCK_DESIGN_RATIO);
    let (n, dec) = (d.geometry.fft_len, d.plans.decimation);
    assert_eq!(dec, 4);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    // Every bin up to the coarse Nyquist one, which is complex here (the road's is ~0).
    let spectrum: Vec<Complex<f64>> = (0..=n / (2 * dec))
        .map(|_| Complex::new(StandardNormal.sample(&mut rng), StandardNormal.sample(&mut rng)))
        .collect();
    let inverse = RealFftPlanner::<f64>::new().plan_fft_inverse(n);
    let first = d.geometry.half + d.geometry.margin;
    for shift in 0..dec {
        let mut full = vec![Complex::new(0.0, 0.0); n / 2 + 1];
        for (k, (f, s)) in full.iter_mut().zip(&spectrum).enumerate() {
            let (sin, cos) = (-2.0 * std::f64::consts::PI * (k * shift) as f64 / n as f64).sin_cos();
            *f = s * Complex::new(cos, sin);
        }
        full[0].im = 0.0;
        let mut line = inverse.make_output_vec();
        inverse.process(&mut full, &mut line).expect("sizes from the plan");
        let expected = &line[first..first + d.geometry.block_len];
        let scale = expected.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let got = d.road_samples(&spectrum, shift, None);
        let worst = got.iter().zip(expected).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-12 * scale, "shift {shift}: {worst:e} of {scale:e}");
    }
}

#[test]
fn a_block_is_the_same_whether_its_noise_was_carried_or_drawn() {
    let d = design(&FOOTPRINT, BLOCK_DESIGN_RATIO);
    let drawn = d.block_on(5, 2, 1, true);
    let carried_lines = |d: &StreamDesign| d.carried_noise.lock().unwrap().lines.len();
    // Block 2 kept block 3's shared noise, once even where it is made again; a fresh design
    // has none to give.
    assert_eq!(carried_lines(&d), d.noise_lines.len());
    assert!(d.block_on(5, 2, 1, true) == drawn);
    assert_eq!(carried_lines(&d), d.noise_lines.len());
    let fresh = design(&FOOTPRINT, BLOCK_DESIGN_RATIO);
    fresh.block_on(5, 1, 1, true);
    let carried = fresh.block_on(5, 2, 1, true);
    // Block 1's noise taken by block 2, block 2's kept for block 3.
    assert_eq!(carried_lines(&fresh), d.noise_lines.len());
    assert!(carried == drawn, "carried noise changes the road's bits");
}

#[test]
fn point_contact_reads_the_centre_lines_of_the_footprint_road() {
    let layout = SurfaceLayout::new(&Params::default(), 5);
    let centre = layout.tracks[1].centre_line;
    let point = design(&[RoadOutput::Track { track: 1, contact: Contact::Point }], BLOCK_DESIGN_RATIO);
    let line = design(&[RoadOutput::Line(centre), RoadOutput::Line(0)], BLOCK_DESIGN_RATIO);
    assert_eq!(point.noise_lines, [0, 1], "the centre lines lead the factor");
    assert_eq!(point.samples(9, 500, 1000)[0], line.samples(9, 500, 1000)[0]);
}

#[test]
fn along_track_taps_follow_the_continuous_patch_average() {
    // 0.2 m patch on 0.01 m samples, band to 10 cycles/m: 0.1 cycles/sample.
    let (h, top) = (10.0, 0.1);
    let w = along_track_weights(h, 12, top);
    assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-14);
    let mut worst: f64 = 0.0;
    for j in 0..=1000 {
        let f = top * j as f64 / 1000.0;
        let response: f64 =
            w.iter().enumerate().map(|(i, x)| x * (2.0 * std::f64::consts::PI * f * (i as f64 - 12.0)).cos()).sum();
        worst = worst.max((response - along_track_average(f, 2.0 * h)).abs());
    }
    let largest = w.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    eprintln!("along-track FIR: worst response error {worst:.2e} over the band, largest tap {largest:.3e}");
    assert!(worst < 1e-4, "{worst}");
}

#[test]
fn same_seed_same_road_and_later_outputs_do_not_change_the_draw() {
    let l = layout();
    let grid = RoadGrid::covering(200.0, 0.02, SpatialBand::default(), DEFAULT_WAVINESS);
    let a = generate(&l, &grid, 7, &[RoadOutput::Line(3)], 0);
    assert_eq!(a, generate(&l, &grid, 7, &[RoadOutput::Line(3)], 0));
    // An output's row of the factor depends on the rows before it only.
    let b = generate(&l, &grid, 7, &[RoadOutput::Line(3), RoadOutput::Line(0)], 0);
    let scale = a[0].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(a[0].iter().zip(&b[0]).all(|(x, y)| (x - y).abs() <= 1e-12 * scale));
    let c = generate(&l, &grid, 8, &[RoadOutput::Line(3)], 0);
    assert_ne!(a[0], c[0]);
}

/// Band averages (1/3 octave) of the Welch PSD over several realisations of waviness w,
/// against the class line, and of the measured coherence against γ_w(z), for the two wheel
/// tracks (ρ = 2c) and two neighbouring lines of one footprint. Returns the worst errors
/// (error, band centre cycles/m) of the PSD and of the coherence.
fn worst_psd_and_coherence_errors(waviness: f64, dx_m: f64) -> ((f64, f64), (f64, f64)) {
    let l = layout();
    // 32 km records, 327 m segments: about 1500 segments over the realisations, so the
    // scatter of the lowest band (two bins) is about 2.5 %, well inside the 10 % bound.
    let grid = RoadGrid::covering(32_000.0, dx_m, SpatialBand::default(), waviness);
    let welch = Welch::new((327.68 / dx_m).round() as usize, 1.0 / grid.dx_m);
    let picked = [l.tracks[0].centre_line, l.tracks[1].centre_line, l.tracks[0].centre_line + 1];
    let nb = welch.n_bins();
    let mut auto = [vec![0.0; nb], vec![0.0; nb], vec![0.0; nb]];
    let mut cross = [vec![0.0; nb], vec![0.0; nb]];
    let realisations = 8;
    for seed in 0..realisations {
        let outputs: Vec<RoadOutput> = picked.iter().map(|&i| RoadOutput::Line(i)).collect();
        let r = generate(&l, &grid, seed, &outputs, 0);
        for (acc, x) in auto.iter_mut().zip(&r) {
            acc.iter_mut().zip(welch.auto(x)).for_each(|(a, p)| *a += p);
        }
        for (acc, other) in cross.iter_mut().zip([&r[1], &r[2]]) {
            acc.iter_mut().zip(welch.cross(&r[0], other)).for_each(|(a, p)| *a += p.re);
        }
    }
    let rho = [picked[1], picked[2]].map(|i| l.lines_y_m[i] - l.lines_y_m[picked[0]]);
    let (mut worst_psd, mut worst_coh) = ((0.0f64, 0.0), (0.0f64, 0.0));
    let mut centre: f64 = 0.025;
    while centre < 8.5 {
        let (lo, hi) = (centre * 2f64.powf(-1.0 / 6.0), centre * 2f64.powf(1.0 / 6.0));
        let bins: Vec<usize> = (1..nb).filter(|&k| (lo..hi).contains(&welch.frequency(k))).collect();
        let band_sum = |v: &Vec<f64>| bins.iter().map(|&k| v[k]).sum::<f64>();
        let expected: f64 =
            bins.iter().map(|&k| displacement_psd(REFERENCE_GD_N0_M3, welch.frequency(k), waviness)).sum();
        let measured = (band_sum(&auto[0]) + band_sum(&auto[1])) / (2.0 * realisations as f64);
        let error = (measured / expected - 1.0).abs();
        if error > worst_psd.0 {
            worst_psd = (error, centre);
        }
        for (pair, other) in [(0, 1), (1, 2)] {
            let measured = band_sum(&cross[pair]) / (band_sum(&auto[0]) * band_sum(&auto[other])).sqrt();
            let want = bins.iter().map(|&k| lateral_coherence(welch.frequency(k), rho[pair], waviness)).sum::<f64>()
                / bins.len() as f64;
            if (measured - want).abs() > worst_coh.0 {
                worst_coh = ((measured - want).abs(), centre);
            }
        }
        centre *= 2f64.powf(1.0 / 3.0);
    }
    eprintln!(
        "w = {waviness}: road PSD: worst 1/3-octave band error {worst_psd:?}; coherence: worst error {worst_coh:?}"
    );
    (worst_psd, worst_coh)
}

#[test]
fn welch_psd_follows_the_class_line_and_coherence_follows_z_k1() {
    let (psd, coh) = worst_psd_and_coherence_errors(DEFAULT_WAVINESS, 0.04);
    // Bounds set at 3× what the whole-record generator measured (0.031, 0.0092), kept for
    // the streamed road: it measures 0.081 (the lowest band, 0.025 cycles/m, two Welch
    // bins) and 0.014 with these seeds, 0.024 and 0.0062 over 40 realisations, so the
    // lowest band's excess here is scatter plus the Welch window's +2 % bias on the
    // steep spectrum, not the filter (fixed seeds: the estimates are deterministic).
    assert!(psd.0 < 0.095, "worst PSD band error {psd:?} (error, band centre cycles/m)");
    assert!(coh.0 < 0.028, "worst coherence error {coh:?} (error, band centre cycles/m)");
}

#[test]
fn roads_of_waviness_3_follow_their_line_and_coherence() {
    let (psd, coh) = worst_psd_and_coherence_errors(3.0, 0.04);
    // 3× what the whole-record generator measured, 0.041 (the lowest band: the steeper
    // slope bends the Welch estimate more) and 0.012; the streamed road measures 0.095
    // (same band and seeds as above) and 0.018.
    assert!(psd.0 < 0.125, "worst PSD band error {psd:?} (error, band centre cycles/m)");
    assert!(coh.0 < 0.037, "worst coherence error {coh:?} (error, band centre cycles/m)");
}

#[test]
fn noise_is_drawn_as_coarse_as_the_band_allows() {
    let band = SpatialBand::default();
    let decimation = |dx_m: f64| {
        let layout = layout();
        StreamDesign::new(&layout, dx_m, band, DEFAULT_WAVINESS, &FOOTPRINT).plans.decimation
    };
    // Coarse Nyquist 1/(2·d·Δx) above the band's 10 cycles/m: 12.5 at d = 4 on 1 cm.
    assert_eq!([0.01, 0.02, 0.04].map(decimation), [4, 2, 1]);
}

#[test]
fn a_band_that_nears_the_likely_grids_nyquist_gets_the_grid_its_check_picks() {
    // 12.49 cycles/m on 1 cm samples: below the 4 cm grid's Nyquist (12.5), so that grid is
    // the likely one, but the window's leakage reaches past it.
    let band = SpatialBand { lo_cpm: 0.011, hi_cpm: 12.49 };
    let d = StreamDesign::new(&layout(), 0.01, band, DEFAULT_WAVINESS, &FOOTPRINT);
    let fft_len = d.geometry.fft_len;
    assert_eq!(likely_decimation(0.01, band, fft_len), 4);
    assert_eq!(likely_decimation(0.01, SpatialBand::default(), fft_len), 4);
    assert_eq!(d.plans.decimation, 2);
    // The whole filter is on that grid.
    assert_eq!(d.plans.forward.len(), fft_len / 2);
    assert_eq!(d.plans.inverse.len(), fft_len / 2);
    assert_eq!(d.plans.phase_ramps.len(), 1);
    let bins = fft_len / 4 + 1;
    assert!(d.response.iter().flatten().flatten().all(|h| h.len() == bins));
}

/// The class line of the default band on 1 cm samples, through the solver's design length,
/// with a smooth coherence-like factor on it; its window; design_len; fft_len.
fn smooth_default_design() -> (Vec<f64>, Vec<f64>, usize, usize) {
    let (dx_m, band, design_len) = (0.01, SpatialBand::default(), MAX_DESIGN_LEN);
    let (half, fft_len) = (design_len / 2, BLOCK_DESIGN_RATIO * design_len);
    let design: Vec<f64> = (0..=half)
        .map(|bin| {
            let n = bin as f64 / (design_len as f64 * dx_m);
            let factor = 1.0 / (1.0 + (n / 0.3).powi(2)).sqrt();
            if bin > 0 && band.contains(n) {
                displacement_psd(1.0, n, DEFAULT_WAVINESS).sqrt() * factor
            } else {
                0.0
            }
        })
        .collect();
    (design, hann_half(half), design_len, fft_len)
}

/// `design`'s block response on the noise grid of `d`, through plans of its own.
fn response_on(design: &[f64], window: &[f64], d: usize, fft_len: usize) -> Vec<f64> {
    let design_len = 2 * (window.len() - 1);
    let mut planner = RealFftPlanner::<f64>::new();
    let (inverse, forward) = (planner.plan_fft_inverse(design_len / d), planner.plan_fft_forward(fft_len / d));
    block_response(&design[..=design_len / (2 * d)], window, d, fft_len, &*inverse, &*forward).unwrap()
}

#[test]
fn responses_from_the_coarse_grid_are_the_full_grid_ones() {
    // The full-grid transforms define the response.
    let (design, window, _, fft_len) = smooth_default_design();
    let full = response_on(&design, &window, 1, fft_len);
    let d = noise_decimation(&full, fft_len);
    assert_eq!(d, 4, "12.5 cycles/m, the coarse Nyquist frequency, lies above the band");
    let coarse = response_on(&design, &window, d, fft_len);
    let peak = full.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let worst = coarse.iter().zip(&full).map(|(c, f)| (c - f).abs()).fold(0.0, f64::max);
    eprintln!("coarse-grid responses: worst difference {:.2e} of the peak", worst / peak);
    // The full response above the cut, folded d − 1 times, plus round-off.
    assert!(worst <= (d - 1) as f64 * DROPPED_RESPONSE_FRACTION * peak, "{worst:e} of {peak:e}");
    assert_eq!(coarse.len(), fft_len / (2 * d) + 1);
}

#[test]
fn the_grid_check_assembled_from_the_likely_grids_phases_is_the_full_grid_response() {
    // What the check compares with DROPPED_RESPONSE_FRACTION of the peak on each bin above a
    // cut: the phases must give the full-grid transforms' bins within those transforms' own
    // round-off, ε·log2(fft_len) of the peak (4.2e-15, below a half of the fraction).
    let (design, window, design_len, fft_len) = smooth_default_design();
    let full = response_on(&design, &window, 1, fft_len);
    let peak = full.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let round_off = f64::EPSILON * (fft_len as f64).log2() * peak;
    for d in [1, 2, 4] {
        let assembled = full_block_response(
            &design,
            &window,
            fft_len,
            &CoarsePlans::new(fft_len, d),
            &*design_inverse(design_len, d),
        );
        assert_eq!(assembled.len(), full.len());
        let worst = assembled.iter().zip(&full).map(|(a, f)| (a - f).abs()).fold(0.0, f64::max);
        eprintln!("d = {d}: assembled full response, worst difference {:.2e} of the peak", worst / peak);
        assert!(worst <= round_off, "d = {d}: {worst:e} of {peak:e}");
        assert_eq!(noise_decimation(&assembled, fft_len), noise_decimation(&full, fft_len), "d = {d}");
    }
}

#[test]
fn roads_on_the_coarse_noise_grid_follow_their_line_and_coherence() {
    // The solver's 1 cm spacing draws the noise every 4 cm (see the test above): the same
    // statistics as the 4 cm road, whose noise is drawn on every sample.
    let (psd, coh) = worst_psd_and_coherence_errors(DEFAULT_WAVINESS, 0.01);
    assert!(psd.0 < 0.095, "worst PSD band error {psd:?} (error, band centre cycles/m)");
    assert!(coh.0 < 0.028, "worst coherence error {coh:?} (error, band centre cycles/m)");
}
