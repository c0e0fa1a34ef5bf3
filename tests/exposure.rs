//! Daily exposure under Directive 2002/44/EC (Annex, Part B, seated): the `scenarios` columns
//! follow from the dataset's own seat axes by the Directive's relations, and `analyze` spreads
//! a working day over each class and speed's rides.

mod common;

use common::{ridesweep, run_text, stderr, stdout, table};
use ridesweep::output::table::{column_f64, column_str, read_parquet};

fn close(a: f64, b: f64) -> bool {
    (a / b - 1.0).abs() < 1e-12
}

#[test]
fn daily_exposure_follows_the_directives_relations_on_a_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_text(
        dir.path(),
        "day",
        "[sweep]\nclasses = [\"B\", \"C\"]\nspeeds_kmh = [50, 90]\ndurations_s = [40]\nseeds = [1, 2]\n\
         [solver]\nsettle_s = 5\n[output]\npsd_resolution_hz = 0.5\n",
    );
    let sc = table(&out, "scenarios");
    let col = |name: &str| column_f64(&sc, name).unwrap();
    let (ax, ay, az) = (col("aw_seat_x_m_s2"), col("aw_seat_y_m_s2"), col("aw_seat_z_m_s2"));
    let (vx, vy, vz) = (col("vdv_seat_x_m_s175"), col("vdv_seat_y_m_s175"), col("vdv_seat_z_m_s175"));
    let (a8, eav, elv) = (col("a8_m_s2"), col("hours_to_eav_h"), col("hours_to_elv_h"));
    let (vdv_8h, vdv_eav, t) = (col("vdv_8h_m_s175"), col("hours_to_vdv_eav_h"), col("duration_s"));
    for i in 0..a8.len() {
        let basis = (1.4 * ax[i]).max(1.4 * ay[i]).max(az[i]);
        assert!(close(a8[i], basis), "row {i}: A(8) {} against the basis {basis}", a8[i]);
        // A(8) = a·(T/8 h)^½ equals 0.5 and 1.15 m/s² at those hours.
        assert!(close(a8[i] * (eav[i] / 8.0).sqrt(), 0.5), "row {i}: {} h to the EAV", eav[i]);
        assert!(close(a8[i] * (elv[i] / 8.0).sqrt(), 1.15), "row {i}: {} h to the ELV", elv[i]);
        let vdv_basis = (1.4 * vx[i]).max(1.4 * vy[i]).max(vz[i]);
        assert!(close(vdv_8h[i], vdv_basis * (28_800.0 / t[i]).powf(0.25)), "row {i}: VDV(8 h) {}", vdv_8h[i]);
        assert!(close(vdv_basis * (vdv_eav[i] * 3600.0 / t[i]).powf(0.25), 9.1), "row {i}: {} h", vdv_eav[i]);
        // At constant speed the seat's horizontal axes are the paper's squared angular rates,
        // far below the vertical: z sets both bases.
        assert_eq!((basis, vdv_basis), (az[i], vz[i]), "row {i}");
    }
    let o = ridesweep(&["analyze", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("Daily exposure (Directive 2002/44/EC"), "{}", stdout(&o));
    assert!(stdout(&o).contains("not a safe limit"), "{}", stdout(&o));
    // One working day spread over the two seeds of each class and speed: A(8)² and VDV⁴ add.
    let days = read_parquet(&out.join("analysis/daily_exposure.parquet")).unwrap().1;
    let (class, speed) = (column_str(&sc, "roughness_class").unwrap(), col("speed_kmh"));
    let (day_class, day_speed) =
        (column_str(&days, "roughness_class").unwrap(), column_f64(&days, "speed_kmh").unwrap());
    let day = |name: &str| column_f64(&days, name).unwrap();
    let (day_a8, day_eav, day_elv, day_vdv_eav) =
        (day("a8_m_s2"), day("hours_to_eav_h"), day("hours_to_elv_h"), day("hours_to_vdv_eav_h"));
    assert_eq!(day_class.len(), 4, "two classes × two speeds");
    for d in 0..day_class.len() {
        let rows: Vec<usize> =
            (0..a8.len()).filter(|&i| class[i] == day_class[d] && speed[i] == day_speed[d]).collect();
        assert_eq!(rows.len(), 2);
        let a8_day = (rows.iter().map(|&i| a8[i] * a8[i]).sum::<f64>() / 2.0).sqrt();
        let vdv_day = (rows.iter().map(|&i| vdv_8h[i].powi(4)).sum::<f64>() / 2.0).powf(0.25);
        assert!(close(day_a8[d], a8_day), "{} {}: {} vs {a8_day}", day_class[d], day_speed[d], day_a8[d]);
        assert!(close(day_eav[d], 8.0 * (0.5 / a8_day).powi(2)), "{}", day_eav[d]);
        assert!(close(day_elv[d], 8.0 * (1.15 / a8_day).powi(2)), "{}", day_elv[d]);
        assert!(close(day_vdv_eav[d], 8.0 * (9.1 / vdv_day).powi(4)), "{}", day_vdv_eav[d]);
    }
}
