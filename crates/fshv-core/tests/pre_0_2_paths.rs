//! The paths of 0.1, before the layers of issue #20 moved their modules, still name the
//! same items: downstream code written against them keeps compiling.
use fshv_core::plant::flap_limits as now;

#[test]
fn the_flap_limits_keep_their_root_paths() {
    let old: fshv_core::FlapLimits = now::FlapLimits::TYPICAL;
    let also: fshv_core::flap_limits::FlapLimits = old;
    assert_eq!(also, now::FlapLimits::TYPICAL);
    let _: fshv_core::flap_limits::LimitCounters = now::LimitCounters::new();
    assert_eq!(
        fshv_core::flap_limits::LIMIT_METRIC_NAMES,
        now::LIMIT_METRIC_NAMES
    );
}

#[cfg(feature = "std")]
#[test]
fn the_sensors_and_the_spreading_keep_their_root_paths() {
    use fshv_core::{plant::sensors, sea::spreading};
    let _: fshv_core::sensors::SensorSpec = sensors::SensorSpec::TYPICAL;
    assert_eq!(fshv_core::sensors::CHANNELS, sensors::CHANNELS);
    let _: fshv_core::spreading::Spreading = spreading::Spreading::Cos2;
    assert_eq!(fshv_core::spreading::MAX_S, spreading::MAX_S);
}
