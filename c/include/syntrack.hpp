/*
 * syntrack.hpp: a header-only C++17 wrapper of the C library (syntrack.h), for C++ callers such
 * as a ros2_control controller. No exceptions, no allocation, no RTTI needed: it builds with
 * -fno-exceptions -fno-rtti, and every function is noexcept.
 *
 *     auto controller = syntrack::Controller::create(config);   // syn_init
 *     if (!controller.ok()) { controller.status_name() names the first bad field }
 *     every dt_s:
 *         syntrack::Step step = controller.step(reference, measurement);   // syn_step
 *         apply(step.torques_Nm[0], step.torques_Nm[1]);   // right, left; zero on a refusal
 *
 * The real type is the library's (syntrack::real = syn_real_t): compile with the same
 * -DSYN_REAL as the library you link (double by default, float). The conventions of the
 * inputs and outputs are syntrack.h's.
 */
#ifndef SYNTRACK_HPP
#define SYNTRACK_HPP

#include <array>

#include "syntrack.h"

namespace syntrack {

using real = syn_real_t;

/* The field or condition a status names ("ok", "k_x", "a non-finite input", ...). */
inline const char *status_name(syn_status_t status) noexcept
{
    return syn_status_name(status);
}

/* One control period's result. */
struct Step {
    syn_status_t status;              /* SYN_OK, or why the step was refused */
    std::array<real, 2> torques_Nm;   /* {right, left} to apply: limited; zero unless ok()
                                         (and for SYN_KIND_KINEMATIC, which commands
                                         output.v_c_m_s, output.omega_c_rad_s instead) */
    syn_output_t output;              /* everything syn_step gives: commanded torques, (v_c,
                                         omega_c), errors, V, saturation flags */
    bool ok() const noexcept { return status == SYN_OK; }
};

/* A controller (syn_controller_t: config and memory) held by value. create() runs syn_init;
 * a controller whose config was refused, or a default-constructed one, never steps: step()
 * returns that status with zero torques and output. Copying one copies its memory (a
 * snapshot of the controller); nothing needs releasing. */
class Controller {
public:
    /* Validate the config and start from rest; check ok() (or status()) before stepping. */
    [[nodiscard]] static Controller create(const syn_config_t &config) noexcept
    {
        Controller controller;
        controller.status_ = syn_init(&controller.controller_, &config);
        return controller;
    }

    /* No config yet (a member to create() later): status() is syn_init's answer to none,
     * SYN_BAD_POINTER, and step() refuses with it. */
    Controller() noexcept : controller_{}, status_{syn_init(&controller_, nullptr)} {}

    bool ok() const noexcept { return status_ == SYN_OK; }
    /* syn_init's status: SYN_OK or the first bad field of the config */
    syn_status_t status() const noexcept { return status_; }
    const char *status_name() const noexcept { return syn_status_name(status_); }

    /* One control period (syn_step); refused with status() when the config was. */
    [[nodiscard]] Step step(const syn_reference_t &reference,
                            const syn_measurement_t &measurement) noexcept
    {
        Step result;  /* not zeroed first: syn_step fills the output, zeros on a refusal */
        if (!ok()) {
            result = Step{};
            result.status = status_;
            return result;
        }
        result.status = syn_step(&controller_, &reference, &measurement, &result.output);
        result.torques_Nm = {result.output.tau_right_Nm, result.output.tau_left_Nm};
        if (!result.ok()) {
            result.torques_Nm = {};
        }
        return result;
    }

    /* Forget the memory, as after create(); the config stays. */
    void reset() noexcept
    {
        if (ok()) {
            syn_reset(&controller_);
        }
    }

    /* What the controller carries between periods; restore() sets it (e.g. to hand over from
     * another controller, or to replay a logged state). Ignored when the config was refused. */
    const syn_memory_t &memory() const noexcept { return controller_.memory; }
    void restore(const syn_memory_t &memory) noexcept
    {
        if (ok()) {
            controller_.memory = memory;
        }
    }

    /* the config syn_init accepted (meaningful when ok()) */
    const syn_config_t &config() const noexcept { return controller_.config; }

private:
    syn_controller_t controller_;
    syn_status_t status_;
};

} /* namespace syntrack */

#endif /* SYNTRACK_HPP */
