//! iceoryx2's configuration is pinned in code: a configuration file in the working directory
//! (here one that moves every file under another prefix, as a domain would) changes nothing.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use bridge::pacing::WaitMode;
use bridge::{Namespace, PlantEnd};
use iceoryx2::prelude::*;

#[test]
fn a_stray_config_file_in_the_working_directory_is_not_read() {
    bridge::service::init_logging();
    let dir = std::env::temp_dir().join(format!("bridge-config-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("config")).unwrap();
    std::fs::write(dir.join("config/iceoryx2.toml"), "[global]\nprefix = 'stray_'\n").unwrap();
    std::env::set_current_dir(&dir).unwrap();
    let ns = Namespace::new(&format!("config-{}", std::process::id())).unwrap();
    let _plant = PlantEnd::open(&ns, WaitMode::Spin).unwrap();
    let listed = |config: &Config| {
        let mut names = Vec::new();
        ipc::Service::list(config, |s| {
            names.push(s.static_details.name().as_str().to_string());
            CallbackProgression::Continue
        })
        .unwrap();
        names.contains(&ns.name("sensor"))
    };
    // The file is found and read by whoever asks iceoryx2 for its global configuration ...
    assert_eq!(Config::global_config().global.prefix.as_str(), "stray_");
    // ... but the bridge's services live under iceoryx2's default prefix, not the stray one.
    assert!(listed(bridge::service::config()), "the sensor service is not under the default prefix");
    assert!(!listed(Config::global_config()), "the sensor service was made under the stray prefix");
    let _ = std::fs::remove_dir_all(&dir);
}
