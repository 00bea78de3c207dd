/*
 * A C controller on the bench's runner: the preload plus velocity feedback that cancels the
 * motor's viscous friction, T = T0 + b * w (w the drive's speed feedback, b the friction of the
 * paper's Table 3). The runner does everything else (handshake, numbering, stamps, accounting,
 * signals, summary, live tuning): hil run --controller-cmd ./target/release/c_friction_compensation
 */
#include "resonant_eha.h"

typedef struct friction_compensation {
    double mean_nm;               /* the preload T0, N m */
    double friction_nm_s_per_rad; /* the viscous friction b cancelled, N m s/rad */
} friction_compensation;

static resonant_eha_demand step(void *state, const resonant_eha_sensor_sample *s) {
    const friction_compensation *c = state;
    resonant_eha_demand d = {c->mean_nm + c->friction_nm_s_per_rad * s->channels.motor_speed_rad_per_s, 0, 0};
    return d;
}

int main(int argc, char **argv) {
    friction_compensation c = {1.0, 2e-3};
    resonant_eha_law law = {"c-friction-compensation", &c, step, NULL, NULL};
    /* Both change live: hil tune --namespace NS set friction-nm-s-per-rad=0.003 */
    resonant_eha_param params[] = {
        {"mean-torque-nm", "N*m", &c.mean_nm, -18.0, 18.0, 0, 0},
        {"friction-nm-s-per-rad", "N*m*s/rad", &c.friction_nm_s_per_rad, 0.0, 0.1, 0, 0},
    };
    return resonant_eha_serve_tuned("c_friction_compensation", argc, argv, &law, params, 2, NULL, 0);
}
