//! GMapping's resampling rule on real scans: at every filter update whose
//! effective sample size N_eff = 1/Σw² falls below `resampleThreshold`·N
//! (0.5, GMapping's default), the particles are resampled and their
//! weights reset. Checked step by step on the first 150 scans of the Intel
//! log (../shared/data/slam/intel910_odom.clf) fed straight to the filter.

use sweeper_slam::{ParticleFilter, SlamConfig, SlamFrame};
use sweeper_testkit::shared_data;

#[test]
fn every_update_below_the_threshold_resamples() {
    let Some(log) = shared_data("slam/intel910_odom.clf") else {
        return;
    };
    let rec = sweeper_log::carmen::read_carmen(&log).unwrap();
    let cfg = SlamConfig {
        particles: 10,
        ..SlamConfig::default()
    };
    let n = cfg.particles as f64;
    let threshold = cfg.resample_threshold * n;
    assert!(threshold > 0.0, "the default must resample at all");
    let mut pf = ParticleFilter::new(cfg, 3);
    let (mut updates, mut resampled) = (0, 0);
    for f in rec.scans().take(150) {
        let Some(scan) = f.scan.as_ref() else {
            continue;
        };
        let info = pf.process(&SlamFrame {
            time_s: f.time_s,
            odom: f.odom,
            scan,
            laser_offset: f.laser_offset,
        });
        if !info.updated {
            assert!(
                !info.resampled,
                "resampled without an update at {}",
                f.time_s
            );
            continue;
        }
        updates += 1;
        if info.resampled {
            resampled += 1;
            assert_eq!(info.n_eff, n, "weights not reset after resampling");
        } else {
            assert!(
                info.n_eff >= threshold,
                "update {updates} at {}: N_eff {:.2} < {threshold} and no resampling",
                f.time_s,
                info.n_eff
            );
        }
    }
    eprintln!("{updates} updates, {resampled} resamplings");
    // The check means something only if the rule fired often.
    assert!(
        resampled >= 10,
        "{updates} updates, {resampled} resamplings"
    );
}
