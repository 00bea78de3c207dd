/*
 * The Resonant EHA HIL bridge's contract for C and C++ controllers: the two sample types, their
 * flag bits, live tuning's two payloads, their iceoryx2 type names and the service names. Layout
 * version 1; a test compiles this header and compares every size and offset with the Rust
 * definitions (bridge/src/sample.rs, bridge/src/params.rs).
 *
 * All numbers are little-endian, all fields naturally aligned, no hidden padding. Times are
 * CLOCK_MONOTONIC nanoseconds. Physical quantities are SI.
 *
 * The runner (below, "The runner behind a C ABI"): link libresonant_eha (controller/ffi) and
 * give resonant_eha_serve a step function; it runs the whole protocol. A controller that cannot
 * link it opens the services itself with iceoryx2's C or C++ bindings, these structs as payload
 * and the type names below (C: iox2_service_builder_pub_sub_set_payload_type_details with
 * iox2_type_variant_e_FIXED_SIZE, the name, sizeof and alignof; C++: a payload struct with
 * `static constexpr const char* IOX2_TYPE_NAME`).
 */
#ifndef RESONANT_EHA_H
#define RESONANT_EHA_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* iceoryx2 type names (the Rust #[type_name]s). */
#define RESONANT_EHA_SENSOR_SAMPLE_TYPE_NAME "resonant_eha::SensorSample::v1"
#define RESONANT_EHA_COMMAND_TYPE_NAME "resonant_eha::Command::v1"
#define RESONANT_EHA_PARAM_REQUEST_TYPE_NAME "resonant_eha::ParamRequest::v1"
#define RESONANT_EHA_PARAM_REPLY_TYPE_NAME "resonant_eha::ParamReply::v1"

/* Services of a namespace NS (ipc service type): "NS/sensor", "NS/command" (publish-subscribe),
 * "NS/sensor_ready", "NS/command_ready" (events). The controller's node is "NS/controller". */
#define RESONANT_EHA_DEFAULT_NAMESPACE "resonant-eha"
#define RESONANT_EHA_SENSOR_SERVICE "sensor"
#define RESONANT_EHA_COMMAND_SERVICE "command"
#define RESONANT_EHA_SENSOR_READY_SERVICE "sensor_ready"
#define RESONANT_EHA_COMMAND_READY_SERVICE "command_ready"
#define RESONANT_EHA_CONTROLLER_NODE "controller"

/* SensorSample.flags */
#define RESONANT_EHA_SENSOR_COMMAND_MISSING (1u << 0)  /* the command was not there: the last one held */
#define RESONANT_EHA_SENSOR_COMMAND_LATE (1u << 1)     /* a command came after its deadline */
#define RESONANT_EHA_SENSOR_SAFE_STATE (1u << 2)       /* the plant holds its safe torque */
#define RESONANT_EHA_SENSOR_PEAK_LIMIT (1u << 3)       /* the drive clipped at its peak torque */
#define RESONANT_EHA_SENSOR_CONTINUOUS_LIMIT (1u << 4) /* the drive folded back to its RMS rating */
#define RESONANT_EHA_SENSOR_RELIEF_OPEN (1u << 5)      /* a relief valve was open */
#define RESONANT_EHA_SENSOR_PRESSURE_FLOOR (1u << 6)   /* a line pressure sat on its floor */
#define RESONANT_EHA_SENSOR_COMMAND_REJECTED (1u << 7) /* a command was refused */
#define RESONANT_EHA_SENSOR_END_OF_RUN (1u << 8)       /* the run is over: no measurement, no answer */
#define RESONANT_EHA_SENSOR_HANDSHAKE (1u << 9)        /* answer with a HANDSHAKE command */
#define RESONANT_EHA_SENSOR_OUT_OF_ENVELOPE (1u << 10) /* the model left its envelope (e.g. > 200 bar) */
#define RESONANT_EHA_SENSOR_STALLED (1u << 11)         /* the plant stalled before this tick and moved on */
#define RESONANT_EHA_SENSOR_BACKLOG (1u << 12)         /* a replay's backlog: skipped in the run; the next follows */
#define RESONANT_EHA_SENSOR_KNOWN ((1u << 13) - 1u)    /* every bit above: refuse a sample with another */

/* Command.flags */
#define RESONANT_EHA_COMMAND_INPUT_REJECTED (1u << 0) /* the controller refused the sample */
#define RESONANT_EHA_COMMAND_OUTPUT_LIMITED (1u << 1) /* the controller limited its output */
#define RESONANT_EHA_COMMAND_HANDSHAKE (1u << 2)      /* the answer to a handshake sample */

/* The measured channels, in field order. */
typedef struct resonant_eha_channels {
    double load_cell_force_n;       /* N (net force F_Ne, eq 27) */
    double p1_pa;                   /* Pa absolute */
    double p2_pa;                   /* Pa absolute */
    double resolver_angle_rad;      /* rad in [0, 2 pi) */
    double test_machine_position_m; /* m */
    double cylinder_extension_m;    /* m */
    double motor_speed_rad_per_s;   /* rad/s */
    double motor_current_a;         /* A */
} resonant_eha_channels;

/* One plant tick, plant -> controller: 112 bytes, alignment 8. */
typedef struct resonant_eha_sensor_sample {
    uint64_t seq;                  /* tick number from 0 */
    uint64_t tick_time_ns;         /* scheduled tick time */
    uint64_t send_time_ns;         /* publish time */
    double sim_time_s;             /* simulated time at the end of the tick, s */
    resonant_eha_channels channels;
    double applied_torque_nm;      /* N m after the drive's limits */
    uint32_t flags;                /* RESONANT_EHA_SENSOR_* */
    uint32_t round_trip_ns;        /* of the command applied in this tick (0: none) */
} resonant_eha_sensor_sample;

/* The answer to one sample, controller -> plant: 48 bytes, alignment 8. */
typedef struct resonant_eha_command {
    uint64_t answers_seq;      /* the seq of the sample answered */
    uint64_t seq;              /* command number from 0 */
    double torque_demand_nm;   /* N m */
    uint64_t receive_time_ns;  /* when the sample was received (0 if not stamped) */
    uint64_t send_time_ns;     /* when the command was sent (0 if not stamped) */
    uint32_t flags;            /* RESONANT_EHA_COMMAND_* */
    uint32_t reserved;         /* 0 */
} resonant_eha_command;

/* Live tuning (request-response "NS/parameters/controller" and "NS/parameters/plant", the
 * changes announced on publish-subscribe "NS/parameter_changes"): a request to an owner, 56 bytes,
 * alignment 8. */
typedef struct resonant_eha_param_request {
    uint32_t op;       /* 0 list, 1 get, 2 set */
    uint32_t reserved; /* 0 */
    char name[32];     /* ASCII, NUL-padded */
    double value;      /* set: the new value */
    uint64_t at_tick;  /* set: the tick it applies from (UINT64_MAX: the next) */
} resonant_eha_param_request;

/* One reply (a list gets `count` of them): 120 bytes, alignment 8. */
typedef struct resonant_eha_param_reply {
    uint32_t status;   /* 0 ok, 1 applied, 2 unknown, 3 out of range, 4 refused */
    uint32_t index;    /* its place among the request's replies */
    uint32_t count;    /* how many replies the request gets */
    uint32_t reserved; /* 0; announced on <ns>/parameter_changes: 1 controller, 2 plant */
    char name[32];     /* ASCII, NUL-padded */
    char unit[16];
    char range[16];    /* as text: "(0, 1]" */
    double value;      /* after a set: the new one (NaN: not said) */
    double previous;   /* after a set: the value before (NaN: not said) */
    double min;        /* the range's ends */
    double max;
    uint64_t tick;     /* after a set: the first tick the new value applies to */
} resonant_eha_param_reply;

/*
 * The runner behind a C ABI (libresonant_eha.so or libresonant_eha.a, built by
 * `cargo build --release -p controller-ffi` into target/release; link with -lresonant_eha, and
 * for the static library also -lgcc_s -lutil -lrt -lpthread -lm -ldl). The runner does what
 * the Rust runner does: the runner's flags and HIL_* environment (--help lists them),
 * handshake, numbering, stamps, the input and output checks, end of run, signals, histograms
 * and summary.
 */

/* A step function's answer to one sample. */
typedef struct resonant_eha_demand {
    double torque_nm;  /* N m; a non-finite one is refused: the last torque is sent instead,
                          flagged OUTPUT_LIMITED, and counted (the summary's demands_refused) */
    uint32_t flags;    /* RESONANT_EHA_COMMAND_INPUT_REJECTED | _OUTPUT_LIMITED (others cleared) */
    uint32_t reserved; /* 0 */
} resonant_eha_demand;

/* The law's answer to `sample`, with its own `state`. Called for every sample answered, in
 * order, only with finite samples of known flags (the runner refuses the others and holds the
 * last torque). It must return, and must not throw (C++: catch inside, return a NaN torque). */
typedef resonant_eha_demand (*resonant_eha_step_fn)(void *state, const resonant_eha_sensor_sample *sample);

/* A plant run's start (before its first sample) or end (its end-of-run marker, or the runner
 * stopping within it). */
typedef void (*resonant_eha_run_fn)(void *state);

/* The control law handed to the runner. */
typedef struct resonant_eha_law {
    const char *name;                 /* the summary's `mode`; NULL: "custom" */
    void *state;                      /* handed back to each function */
    resonant_eha_step_fn step;        /* required */
    resonant_eha_run_fn on_run_start; /* may be NULL */
    resonant_eha_run_fn on_run_end;   /* may be NULL */
} resonant_eha_law;

/* Runs the controller program `bin` around `law` with main's `argc` and `argv` until a signal or
 * the plant's end of run. Returns the exit status: 0 clean (or --help printed), 1 a failed run, 2
 * bad flags, files or arguments. An error is printed on stderr as "bin: error: ..." and, when
 * `error` is not NULL, copied into it (at most error_len bytes with the NUL). */
int resonant_eha_serve(const char *bin, int argc, char *const *argv, const resonant_eha_law *law,
                       char *error, size_t error_len);

/* A parameter of the law that live tuning may change (hil tune --namespace NS set NAME=VALUE): the
 * runner checks a change against [min, max] (or [min, max) when below is 1) and writes it to
 * *value between two steps, from the thread that runs the law; the law reads *value at each
 * step. The summary lists each change (parameter_changes). */
typedef struct resonant_eha_param {
    const char *name; /* 1 to 32 ASCII characters, each name once */
    const char *unit; /* at most 16 ASCII characters; NULL: "1" */
    double *value;    /* within the range when serve is called */
    double min;       /* included */
    double max;       /* included unless below */
    uint32_t below;   /* 1: max excluded */
    uint32_t reserved; /* 0 */
} resonant_eha_param;

/* resonant_eha_serve, with the law's n_params parameters (at most 64; NULL with 0). A bad
 * declaration (a name or unit out of bounds or twice, a NULL value, min over max, a value out of
 * its range) is status 2, with its message. */
int resonant_eha_serve_tuned(const char *bin, int argc, char *const *argv, const resonant_eha_law *law,
                             const resonant_eha_param *params, size_t n_params, char *error, size_t error_len);

#ifdef __cplusplus
}
#endif

#endif /* RESONANT_EHA_H */
