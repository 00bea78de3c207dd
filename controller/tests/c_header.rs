//! `controller/include/resonant_eha.h` has the Rust layout: a C program built from it prints every
//! size, alignment, offset, flag and type name, and each is compared with bridge's.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod layout;

use std::path::Path;
use std::process::Command;

const PROGRAM: &str = r#"
#include <stdalign.h>
#include <stddef.h>
#include <stdio.h>
#include "resonant_eha.h"

#define OFF(T, P, f) printf(P ".%s %zu\n", #f, offsetof(T, f))

int main(void) {
    printf("SensorSample.size %zu\nSensorSample.align %zu\n", sizeof(resonant_eha_sensor_sample), alignof(resonant_eha_sensor_sample));
    printf("SensorSample.type_name %s\n", RESONANT_EHA_SENSOR_SAMPLE_TYPE_NAME);
    OFF(resonant_eha_sensor_sample, "SensorSample", seq);
    OFF(resonant_eha_sensor_sample, "SensorSample", tick_time_ns);
    OFF(resonant_eha_sensor_sample, "SensorSample", send_time_ns);
    OFF(resonant_eha_sensor_sample, "SensorSample", sim_time_s);
    OFF(resonant_eha_sensor_sample, "SensorSample", channels);
    OFF(resonant_eha_sensor_sample, "SensorSample", applied_torque_nm);
    OFF(resonant_eha_sensor_sample, "SensorSample", flags);
    OFF(resonant_eha_sensor_sample, "SensorSample", round_trip_ns);
    printf("Channels.size %zu\n", sizeof(resonant_eha_channels));
    OFF(resonant_eha_channels, "Channels", load_cell_force_n);
    OFF(resonant_eha_channels, "Channels", p1_pa);
    OFF(resonant_eha_channels, "Channels", p2_pa);
    OFF(resonant_eha_channels, "Channels", resolver_angle_rad);
    OFF(resonant_eha_channels, "Channels", test_machine_position_m);
    OFF(resonant_eha_channels, "Channels", cylinder_extension_m);
    OFF(resonant_eha_channels, "Channels", motor_speed_rad_per_s);
    OFF(resonant_eha_channels, "Channels", motor_current_a);
    printf("Command.size %zu\nCommand.align %zu\n", sizeof(resonant_eha_command), alignof(resonant_eha_command));
    printf("Command.type_name %s\n", RESONANT_EHA_COMMAND_TYPE_NAME);
    OFF(resonant_eha_command, "Command", answers_seq);
    OFF(resonant_eha_command, "Command", seq);
    OFF(resonant_eha_command, "Command", torque_demand_nm);
    OFF(resonant_eha_command, "Command", receive_time_ns);
    OFF(resonant_eha_command, "Command", send_time_ns);
    OFF(resonant_eha_command, "Command", flags);
    OFF(resonant_eha_command, "Command", reserved);
    printf("ParamRequest.size %zu\nParamRequest.align %zu\n", sizeof(resonant_eha_param_request), alignof(resonant_eha_param_request));
    printf("ParamRequest.type_name %s\n", RESONANT_EHA_PARAM_REQUEST_TYPE_NAME);
    OFF(resonant_eha_param_request, "ParamRequest", op);
    OFF(resonant_eha_param_request, "ParamRequest", reserved);
    OFF(resonant_eha_param_request, "ParamRequest", name);
    OFF(resonant_eha_param_request, "ParamRequest", value);
    OFF(resonant_eha_param_request, "ParamRequest", at_tick);
    printf("ParamReply.size %zu\nParamReply.align %zu\n", sizeof(resonant_eha_param_reply), alignof(resonant_eha_param_reply));
    printf("ParamReply.type_name %s\n", RESONANT_EHA_PARAM_REPLY_TYPE_NAME);
    OFF(resonant_eha_param_reply, "ParamReply", status);
    OFF(resonant_eha_param_reply, "ParamReply", index);
    OFF(resonant_eha_param_reply, "ParamReply", count);
    OFF(resonant_eha_param_reply, "ParamReply", reserved);
    OFF(resonant_eha_param_reply, "ParamReply", name);
    OFF(resonant_eha_param_reply, "ParamReply", unit);
    OFF(resonant_eha_param_reply, "ParamReply", range);
    OFF(resonant_eha_param_reply, "ParamReply", value);
    OFF(resonant_eha_param_reply, "ParamReply", previous);
    OFF(resonant_eha_param_reply, "ParamReply", min);
    OFF(resonant_eha_param_reply, "ParamReply", max);
    OFF(resonant_eha_param_reply, "ParamReply", tick);
    printf("SensorFlags.COMMAND_MISSING %u\n", RESONANT_EHA_SENSOR_COMMAND_MISSING);
    printf("SensorFlags.COMMAND_LATE %u\n", RESONANT_EHA_SENSOR_COMMAND_LATE);
    printf("SensorFlags.SAFE_STATE %u\n", RESONANT_EHA_SENSOR_SAFE_STATE);
    printf("SensorFlags.PEAK_LIMIT %u\n", RESONANT_EHA_SENSOR_PEAK_LIMIT);
    printf("SensorFlags.CONTINUOUS_LIMIT %u\n", RESONANT_EHA_SENSOR_CONTINUOUS_LIMIT);
    printf("SensorFlags.RELIEF_OPEN %u\n", RESONANT_EHA_SENSOR_RELIEF_OPEN);
    printf("SensorFlags.PRESSURE_FLOOR %u\n", RESONANT_EHA_SENSOR_PRESSURE_FLOOR);
    printf("SensorFlags.COMMAND_REJECTED %u\n", RESONANT_EHA_SENSOR_COMMAND_REJECTED);
    printf("SensorFlags.END_OF_RUN %u\n", RESONANT_EHA_SENSOR_END_OF_RUN);
    printf("SensorFlags.HANDSHAKE %u\n", RESONANT_EHA_SENSOR_HANDSHAKE);
    printf("SensorFlags.OUT_OF_ENVELOPE %u\n", RESONANT_EHA_SENSOR_OUT_OF_ENVELOPE);
    printf("SensorFlags.STALLED %u\n", RESONANT_EHA_SENSOR_STALLED);
    printf("SensorFlags.BACKLOG %u\n", RESONANT_EHA_SENSOR_BACKLOG);
    printf("SensorFlags.KNOWN %u\n", RESONANT_EHA_SENSOR_KNOWN);
    printf("CommandFlags.INPUT_REJECTED %u\n", RESONANT_EHA_COMMAND_INPUT_REJECTED);
    printf("CommandFlags.OUTPUT_LIMITED %u\n", RESONANT_EHA_COMMAND_OUTPUT_LIMITED);
    printf("CommandFlags.HANDSHAKE %u\n", RESONANT_EHA_COMMAND_HANDSHAKE);
    return 0;
}
"#;

#[test]
fn the_c_header_has_the_rust_layout() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("c-header-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (source, program) = (dir.join("layout.c"), dir.join("layout"));
    std::fs::write(&source, PROGRAM).unwrap();
    let include = Path::new(env!("CARGO_MANIFEST_DIR")).join("include");
    for std in ["-std=c11", "-std=c17"] {
        let out = Command::new("cc")
            .args([std, "-Wall", "-Wextra", "-Werror", "-pedantic", "-I"])
            .arg(&include)
            .arg(&source)
            .arg("-o")
            .arg(&program)
            .output()
            .expect("a C compiler, `cc`");
        assert!(out.status.success(), "cc {std}: {}", String::from_utf8_lossy(&out.stderr));
        let run = Command::new(&program).output().unwrap();
        assert!(run.status.success());
        layout::assert_same("the C header", &layout::parse(&String::from_utf8_lossy(&run.stdout)));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
