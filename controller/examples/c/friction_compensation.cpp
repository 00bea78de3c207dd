// A C++ controller on the bench's runner: a class with a step, wrapped for the C ABI. The law is
// the C example's (T = T0 + b * w), with a count of the plant runs it saw.
//   hil run --rate-hz 1000 --controller-cmd ./target/release/cpp_friction_compensation
#include <array>
#include <cstdio>
#include <exception>
#include <limits>

#include "resonant_eha.h"

namespace {

class FrictionCompensation {
  public:
    FrictionCompensation(double mean_nm, double friction_nm_s_per_rad)
        : mean_nm_(mean_nm), friction_nm_s_per_rad_(friction_nm_s_per_rad) {}

    double step(const resonant_eha_sensor_sample &s) const {
        return mean_nm_ + friction_nm_s_per_rad_ * s.channels.motor_speed_rad_per_s;
    }

    // What live tuning may change: hil tune --namespace NS set friction-nm-s-per-rad=0.003 (the
    // runner writes the members between two steps, from the thread that runs the law).
    std::array<resonant_eha_param, 2> parameters() {
        return {{{"mean-torque-nm", "N*m", &mean_nm_, -18.0, 18.0, 0, 0},
                 {"friction-nm-s-per-rad", "N*m*s/rad", &friction_nm_s_per_rad_, 0.0, 0.1, 0, 0}}};
    }

    void run_started() { ++runs_; }
    void run_ended() const { std::fprintf(stderr, "cpp_friction_compensation: run %d ended\n", runs_); }

  private:
    double mean_nm_;
    double friction_nm_s_per_rad_;
    int runs_ = 0;
};

// The C ABI's functions around any class with step, run_started and run_ended. Nothing may throw
// across the ABI: an exception becomes a NaN demand, which the runner refuses (it holds the last
// torque and counts it).
template <class Law> resonant_eha_law wrap(const char *name, Law &law) {
    auto step = [](void *state, const resonant_eha_sensor_sample *s) noexcept -> resonant_eha_demand {
        try {
            return {static_cast<Law *>(state)->step(*s), 0, 0};
        } catch (const std::exception &) {
            return {std::numeric_limits<double>::quiet_NaN(), 0, 0};
        }
    };
    auto started = [](void *state) noexcept { static_cast<Law *>(state)->run_started(); };
    auto ended = [](void *state) noexcept { static_cast<Law *>(state)->run_ended(); };
    return {name, &law, step, started, ended};
}

} // namespace

int main(int argc, char **argv) {
    FrictionCompensation law(1.0, 2e-3);
    resonant_eha_law c = wrap("cpp-friction-compensation", law);
    auto params = law.parameters();
    return resonant_eha_serve_tuned("cpp_friction_compensation", argc, argv, &c, params.data(), params.size(), nullptr,
                                    0);
}
