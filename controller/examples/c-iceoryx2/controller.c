/*
 * A minimal C controller for the Resonant EHA bench on the iceoryx2 v0.10 C bindings: it
 * busy-polls NS/sensor and answers on NS/command with the preload plus the cancellation of the
 * motor's viscous friction, T = 1 N m + 2e-3 N m s/rad * motor speed.
 *
 * Environment: HIL_NAMESPACE (default "resonant-eha"); HIL_ON_PLANT_END=exit stops at the
 * plant's end of run, anything else keeps serving the next run.
 * Exit status: 0 on SIGINT/SIGTERM or end of run, 1 on an iceoryx2 error, 2 on a bad namespace.
 */
#define _POSIX_C_SOURCE 200809L /* clock_gettime, sigaction under -std=c11 */

#include "iox2/iceoryx2.h"
#include "resonant_eha.h"

#include <math.h>
#include <signal.h>
#include <stdalign.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

_Static_assert(sizeof(resonant_eha_sensor_sample) == 112 && alignof(resonant_eha_sensor_sample) == 8, "SensorSample");
_Static_assert(sizeof(resonant_eha_command) == 48 && alignof(resonant_eha_command) == 8, "Command");

#define PRELOAD_NM 1.0
#define VISCOUS_NM_S_PER_RAD 2e-3
#define NAME_CAPACITY 256

static volatile sig_atomic_t g_stop = 0;
static void on_signal(int signo) { (void) signo; g_stop = 1; }

/* Every iceoryx2 handle: NULL until created, released in reverse order by release(). */
typedef struct {
    iox2_node_name_h node_name;
    iox2_node_h node;
    iox2_service_name_h sensor_name, command_name;
    iox2_port_factory_pub_sub_h sensor_service, command_service;
    iox2_subscriber_h subscriber;
    iox2_publisher_h publisher;
} handles;

/* Measurement samples only: handshake and end-of-run samples are neither counted nor numbered. */
typedef struct { uint64_t received, sent, skipped, rejected, run_sent; } counts; /* run_sent: this plant run's commands */

static uint64_t now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t) ts.tv_sec * 1000000000u + (uint64_t) ts.tv_nsec;
}

/* One line on stderr (the code, its meaning, what was being done); returns 1, the exit status
 * (the port helpers return its negation, -1). */
static int fail(const char* what, const char* name, int rc, const char* meaning) {
    fprintf(stderr, "controller: iceoryx2 error %d (%s) while %s%s\n", rc, meaning ? meaning : "?", what, name);
    return 1;
}

/* "NS/leaf" into out; false (with a message) if it does not fit. */
static bool join(char out[NAME_CAPACITY], const char* ns, const char* leaf) {
    int len = snprintf(out, NAME_CAPACITY, "%s/%s", ns, leaf);
    if (len > 0 && len < NAME_CAPACITY) return true;
    fprintf(stderr, "controller: namespace too long: %s\n", ns);
    return false;
}

/* Opens (or creates, with the bench's settings) one publish-subscribe service of fixed-size payload. */
static int open_service(iox2_node_h* node, const char* ns, const char* leaf, const char* type_name, size_t size,
                        size_t align, size_t max_subscribers, iox2_service_name_h* name,
                        iox2_port_factory_pub_sub_h* service) {
    char full[NAME_CAPACITY];
    if (!join(full, ns, leaf)) return 2;
    int rc = iox2_service_name_new(NULL, full, strlen(full), name);
    if (rc != IOX2_OK)
        return fail("creating the service name ", full, rc,
                    iox2_semantic_string_error_string((iox2_semantic_string_error_e) rc));
    iox2_service_builder_h base = iox2_node_service_builder(node, NULL, iox2_cast_service_name_ptr(*name));
    iox2_service_builder_pub_sub_h builder = iox2_service_builder_pub_sub(base);
    rc = iox2_service_builder_pub_sub_set_payload_type_details(
        &builder, iox2_type_variant_e_FIXED_SIZE, type_name, strlen(type_name), size, align);
    if (rc != IOX2_OK) return fail("setting the payload type of ", full, rc, "type detail error");
    /* The bridge's own settings: whichever end starts first creates the same service. */
    iox2_service_builder_pub_sub_set_max_publishers(&builder, 1);
    iox2_service_builder_pub_sub_set_max_subscribers(&builder, max_subscribers);
    iox2_service_builder_pub_sub_set_history_size(&builder, 0);
    iox2_service_builder_pub_sub_set_subscriber_max_buffer_size(&builder, 4096);
    iox2_service_builder_pub_sub_set_enable_safe_overflow(&builder, true);
    rc = iox2_service_builder_pub_sub_open_or_create(builder, NULL, service); /* consumes the builder */
    if (rc != IOX2_OK)
        return fail("opening the service ", full, rc,
                    iox2_pub_sub_open_or_create_error_string((iox2_pub_sub_open_or_create_error_e) rc));
    return 0;
}

/* Node, both services, then the sensor subscriber before the command publisher (as the bridge does). */
static int setup(handles* h, const char* ns) {
    char name[NAME_CAPACITY];
    if (!join(name, ns, RESONANT_EHA_CONTROLLER_NODE)) return 2;
    int rc = iox2_node_name_new(NULL, name, strlen(name), &h->node_name);
    if (rc != IOX2_OK)
        return fail("creating the node name ", name, rc,
                    iox2_semantic_string_error_string((iox2_semantic_string_error_e) rc));
    iox2_node_builder_h node_builder = iox2_node_builder_new(NULL);
    iox2_node_builder_set_name(&node_builder, iox2_cast_node_name_ptr(h->node_name));
    /* Our own SIGINT/SIGTERM handler stops the loop: iceoryx2 registers none. */
    iox2_node_builder_set_signal_handling_mode(&node_builder, iox2_signal_handling_mode_e_DISABLED);
    rc = iox2_node_builder_create(node_builder, NULL, iox2_service_type_e_IPC, &h->node); /* consumes it */
    if (rc != IOX2_OK)
        return fail("creating the node ", name, rc,
                    iox2_node_creation_failure_string((iox2_node_creation_failure_e) rc));
    rc = open_service(&h->node, ns, RESONANT_EHA_SENSOR_SERVICE, RESONANT_EHA_SENSOR_SAMPLE_TYPE_NAME,
                      sizeof(resonant_eha_sensor_sample), alignof(resonant_eha_sensor_sample), 8, &h->sensor_name,
                      &h->sensor_service);
    if (rc != 0) return rc;
    rc = open_service(&h->node, ns, RESONANT_EHA_COMMAND_SERVICE, RESONANT_EHA_COMMAND_TYPE_NAME,
                      sizeof(resonant_eha_command), alignof(resonant_eha_command), 4, &h->command_name,
                      &h->command_service);
    if (rc != 0) return rc;
    iox2_port_factory_subscriber_builder_h sub_builder =
        iox2_port_factory_pub_sub_subscriber_builder(&h->sensor_service, NULL);
    iox2_port_factory_subscriber_builder_set_buffer_size(&sub_builder, 64);
    rc = iox2_port_factory_subscriber_builder_create(sub_builder, NULL, &h->subscriber);
    if (rc != IOX2_OK)
        return fail("subscribing to sensor samples", "", rc,
                    iox2_subscriber_create_error_string((iox2_subscriber_create_error_e) rc));
    iox2_port_factory_publisher_builder_h pub_builder =
        iox2_port_factory_pub_sub_publisher_builder(&h->command_service, NULL);
    rc = iox2_port_factory_publisher_builder_create(pub_builder, NULL, &h->publisher);
    if (rc != IOX2_OK)
        return fail("creating the command publisher (is another controller running?)", "", rc,
                    iox2_publisher_create_error_string((iox2_publisher_create_error_e) rc));
    return 0;
}

static void release(handles* h) {
    if (h->publisher) iox2_publisher_drop(h->publisher);
    if (h->subscriber) iox2_subscriber_drop(h->subscriber);
    if (h->command_service) iox2_port_factory_pub_sub_drop(h->command_service);
    if (h->sensor_service) iox2_port_factory_pub_sub_drop(h->sensor_service);
    if (h->command_name) iox2_service_name_drop(h->command_name);
    if (h->sensor_name) iox2_service_name_drop(h->sensor_name);
    if (h->node) iox2_node_drop(h->node);
    if (h->node_name) iox2_node_name_drop(h->node_name);
}

/* Takes one sample if one is waiting, copies it out and releases it at once: 1 got one, 0 none, -1 error. */
static int receive(handles* h, resonant_eha_sensor_sample* out) {
    static iox2_sample_t storage; /* reusable: the sample is dropped before the next receive */
    iox2_sample_h sample = NULL;
    int rc = iox2_subscriber_receive(&h->subscriber, &storage, &sample);
    if (rc != IOX2_OK)
        return -fail("receiving a sensor sample", "", rc, iox2_receive_error_string((iox2_receive_error_e) rc));
    if (sample == NULL) return 0;
    const void* payload = NULL;
    iox2_sample_payload(&sample, &payload, NULL);
    memcpy(out, payload, sizeof *out);
    iox2_sample_drop(sample);
    return 1;
}

/* Loans, fills and sends one command; stamps send_time_ns last when asked. 0 or -1. */
static int publish(handles* h, resonant_eha_command* command, bool stamp) {
    static iox2_sample_mut_t storage; /* reusable: sending releases it */
    iox2_sample_mut_h sample = NULL;
    int rc = iox2_publisher_loan_slice_uninit(&h->publisher, &storage, &sample, 1);
    if (rc != IOX2_OK) return -fail("loaning a command sample", "", rc, iox2_loan_error_string((iox2_loan_error_e) rc));
    void* payload = NULL;
    iox2_sample_mut_payload_mut(&sample, &payload, NULL);
    if (stamp) command->send_time_ns = now_ns();
    memcpy(payload, command, sizeof *command);
    rc = iox2_sample_mut_send(sample, NULL); /* consumes the sample */
    if (rc != IOX2_OK) return -fail("sending a command", "", rc, iox2_send_error_string((iox2_send_error_e) rc));
    return 0;
}

/* One command for one measurement; a non-finite input holds the last torque and is flagged. */
static int answer(handles* h, counts* n, const resonant_eha_sensor_sample* s, uint64_t rx, double* last_torque) {
    const resonant_eha_channels* c = &s->channels;
    bool finite = isfinite(s->sim_time_s) && isfinite(c->load_cell_force_n) && isfinite(c->p1_pa) &&
                  isfinite(c->p2_pa) && isfinite(c->resolver_angle_rad) && isfinite(c->test_machine_position_m) &&
                  isfinite(c->cylinder_extension_m) && isfinite(c->motor_speed_rad_per_s) &&
                  isfinite(c->motor_current_a);
    resonant_eha_command command = {.answers_seq = s->seq, .seq = n->run_sent, .receive_time_ns = rx};
    if (finite) {
        *last_torque = PRELOAD_NM + VISCOUS_NM_S_PER_RAD * c->motor_speed_rad_per_s;
    } else {
        command.flags = RESONANT_EHA_COMMAND_INPUT_REJECTED;
        n->rejected++;
    }
    command.torque_demand_nm = *last_torque;
    if (publish(h, &command, true) != 0) return -1;
    n->sent++;
    n->run_sent++; /* each plant run numbers its commands from 0 */
    return 0;
}

/* Busy-polls until a signal, an error, or an end of run with HIL_ON_PLANT_END=exit. */
static int serve(handles* h, counts* n, bool exit_at_end) {
    double last_torque = 0.0; /* held for rejected inputs, as the Rust runner's guard does */
    while (!g_stop) {
        resonant_eha_sensor_sample s, newest = {0};
        uint64_t newest_rx = 0;
        bool pending = false;
        int got;
        /* Drain every waiting sample; only the newest measurement is answered. */
        while ((got = receive(h, &s)) == 1) {
            uint64_t rx = now_ns();
            if (s.flags & RESONANT_EHA_SENSOR_END_OF_RUN) {
                if (pending && answer(h, n, &newest, newest_rx, &last_torque) != 0) return 1;
                pending = false;
                if (exit_at_end) return 0;
            } else if (s.flags & RESONANT_EHA_SENSOR_HANDSHAKE) {
                resonant_eha_command hello = {.flags = RESONANT_EHA_COMMAND_HANDSHAKE};
                if (publish(h, &hello, false) != 0) return 1;
                n->run_sent = 0;
            } else {
                n->received++;
                if (pending) n->skipped++;
                newest = s;
                newest_rx = rx;
                pending = true;
            }
        }
        if (got < 0 || (pending && answer(h, n, &newest, newest_rx, &last_torque) != 0)) return 1;
    }
    return 0;
}

int main(void) {
    const char* ns = getenv("HIL_NAMESPACE");
    if (ns == NULL || ns[0] == '\0') ns = RESONANT_EHA_DEFAULT_NAMESPACE;
    const char* on_end = getenv("HIL_ON_PLANT_END");
    bool exit_at_end = on_end != NULL && strcmp(on_end, "exit") == 0;

    struct sigaction action;
    memset(&action, 0, sizeof action);
    action.sa_handler = on_signal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, NULL);
    sigaction(SIGTERM, &action, NULL);

    iox2_set_log_level_from_env_or(iox2_log_level_e_ERROR); /* quiet unless IOX2_LOG_LEVEL says otherwise */
    handles h = {0};
    counts n = {0};
    int status = setup(&h, ns);
    if (status == 0) status = serve(&h, &n, exit_at_end);
    printf("controller: %llu samples received, %llu commands sent, %llu skipped, %llu rejected\n",
           (unsigned long long) n.received, (unsigned long long) n.sent, (unsigned long long) n.skipped,
           (unsigned long long) n.rejected);
    release(&h);
    return status;
}
