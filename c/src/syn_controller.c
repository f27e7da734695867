/*
 * One control period of the cascade, in the floating-point order of the simulator's kernels:
 * dispatch.control_step (the kinematic law's command, the memoryless laws' accelerations of
 * synergetic.py and baselines.py), models.py's wheel_torques and the torque limit of
 * closed_loop.py (actuators.clip_torque). The command's rates and shaping are syn_command.h's,
 * the friction feedforward and inverse dynamics syn_dynamics.h's, the laws with memory (PI,
 * integral, bounded) syn_laws.h's. Each function names the one it mirrors; a change there must
 * be made here too (the golden vectors catch a difference).
 */
#include "syn_angle.h"
#include "syn_command.h"
#include "syn_dynamics.h"
#include "syn_internal.h"
#include "syn_laws.h"
#include "syn_math.h"

/* dispatch.control_step: (v_c, omega_c, tau_v, tau_omega) and the errors, V into out */
static void control_step(const syn_config_t *c, syn_memory_t *m, const syn_reference_t *r,
                         const syn_measurement_t *s, syn_output_t *out, syn_real_t *tau_v,
                         syn_real_t *tau_omega)
{
    syn_real_t v = s->v_m_s, omega = s->omega_rad_s;
    /* float: theta in [-pi, pi], for the library's own sine and cosine (syn_math.h); double:
       the simulator's theta (syn_angle.h) */
    syn_real_t heading = heading_reduced(s->theta_rad);
    syn_real_t cth = SYN_COS(heading), sth = SYN_SIN(heading);
    syn_real_t dx = r->x_m - s->x_m, dy = r->y_m - s->y_m;
    syn_real_t e_x = cth * dx + sth * dy;
    syn_real_t e_y = -sth * dx + cth * dy;
    syn_real_t e_theta = heading_error(r->theta_rad, s->theta_rad);
    syn_real_t v_c = r->v_m_s * SYN_COS(e_theta) + c->k_x * e_x;
    syn_real_t omega_c = r->omega_rad_s + (e_y * r->v_m_s + c->k_y * SYN_SIN(e_theta)) / c->k_theta;
    syn_real_t dv_c = SYN_K(0.0), domega_c = SYN_K(0.0);
    syn_real_t dv = SYN_K(0.0), domega = SYN_K(0.0);
    int plain_pi;
    friction_t fr;
    out->e_x_m = e_x;
    out->e_y_m = e_y;
    out->e_theta_rad = e_theta;
    out->lyapunov = SYN_K(0.5) * (e_x * e_x + e_y * e_y)
                    + c->k_theta * (SYN_K(1.0) - SYN_COS(e_theta));
    *tau_v = SYN_K(0.0);
    *tau_omega = SYN_K(0.0);
    if (c->shaping.enabled) { /* the inner loop tracks the shaped command and its exact rate */
        if (!m->shaped_init) {
            m->shaped_v_m_s = v;
            m->shaped_omega_rad_s = omega;
            m->shaped_init = 1;
        }
        shaped_command(&c->shaping, m, c->dt_s, &v_c, &omega_c, &dv_c, &domega_c);
    }
    out->v_c_m_s = v_c;
    out->omega_c_rad_s = omega_c;
    if (c->kind == SYN_KIND_KINEMATIC) {
        return;
    }
    plain_pi = c->kind == SYN_KIND_PI && !c->pi.feedforward; /* needs no v_c', omega_c' */
    fr = friction_feedforward(&c->model, v, omega);
    if (!c->shaping.enabled && !plain_pi) {
        command_rates(c, m, e_x, e_y, e_theta, r, v, omega, v_c, omega_c, &dv_c, &domega_c);
    }
    switch (c->kind) { /* a kind compiled out returns at once (syn_init refused it) */
    case SYN_KIND_PI: {
        syn_real_t rr = c->model.wheel_radius_m;
        syn_real_t ff_v = plain_pi ? SYN_K(0.0) : rr * c->model.linear_inertia_kg * dv_c;
        syn_real_t ff_omega = plain_pi ? SYN_K(0.0)
                              : rr / c->model.half_track_m * c->model.angular_inertia_kgm2
                                    * domega_c;
        if (!plain_pi) { /* and the model's wheel friction, as inverse_dynamics adds it */
            add_friction(&fr, &ff_v, &ff_omega);
        }
        if (SYN_KIND_ENABLED(SYN_KIND_PI)) {
            pi_torques(c, m, v, omega, v_c, omega_c, ff_v, ff_omega, tau_v, tau_omega);
        }
        return;
    }
    case SYN_KIND_SYNERGETIC_INTEGRAL:
        if (SYN_KIND_ENABLED(SYN_KIND_SYNERGETIC_INTEGRAL)) {
            integral_torques(c, m, &fr, v, omega, v_c, omega_c, dv_c, domega_c, tau_v,
                             tau_omega);
        }
        return;
    case SYN_KIND_SYNERGETIC_BOUNDED:
        if (SYN_KIND_ENABLED(SYN_KIND_SYNERGETIC_BOUNDED)) {
            bounded_torques(c, m, &fr, v, omega, v_c, omega_c, dv_c, domega_c, tau_v,
                            tau_omega);
        }
        return;
    case SYN_KIND_SYNERGETIC: /* synergetic.synergetic_accelerations */
        if (!SYN_KIND_ENABLED(SYN_KIND_SYNERGETIC)) {
            return;
        }
        dv = dv_c - (v - v_c) / c->synergetic.T_v_s;
        domega = domega_c - (omega - omega_c) / c->synergetic.T_omega_s;
        break;
    case SYN_KIND_COMPUTED_TORQUE: /* baselines.backstepping_accelerations */
        if (!SYN_KIND_ENABLED(SYN_KIND_COMPUTED_TORQUE)) {
            return;
        }
        dv = dv_c - c->computed_torque.K_v_rad_s * (v - v_c) + e_x;
        domega = domega_c - c->computed_torque.K_omega_rad_s * (omega - omega_c)
                 + c->k_theta * SYN_SIN(e_theta);
        break;
    case SYN_KIND_SMC: { /* baselines.sliding_accelerations */
        syn_real_t s_v = v - v_c;
        syn_real_t s_omega = omega - omega_c;
        if (!SYN_KIND_ENABLED(SYN_KIND_SMC)) {
            return;
        }
        dv = dv_c - c->smc.lambda_rad_s * s_v
             - c->smc.eta_v_m_s2 * saturate(s_v / c->smc.boundary_v_m_s, SYN_K(1.0));
        domega = domega_c - c->smc.lambda_rad_s * s_omega
                 - c->smc.eta_omega_rad_s2
                       * saturate(s_omega / c->smc.boundary_omega_rad_s, SYN_K(1.0));
        break;
    }
    case SYN_KIND_KINEMATIC:
    default:
        return; /* syn_init admits no other kind */
    }
    inverse_dynamics(&c->model, &fr, v, omega, dv, domega, tau_v, tau_omega);
}

static int finite(syn_real_t x)
{
    return isfinite(x) != 0;
}

static void zero_output(syn_output_t *out)
{
    out->tau_right_Nm = SYN_K(0.0);
    out->tau_left_Nm = SYN_K(0.0);
    out->tau_right_cmd_Nm = SYN_K(0.0);
    out->tau_left_cmd_Nm = SYN_K(0.0);
    out->v_c_m_s = SYN_K(0.0);
    out->omega_c_rad_s = SYN_K(0.0);
    out->e_x_m = SYN_K(0.0);
    out->e_y_m = SYN_K(0.0);
    out->e_theta_rad = SYN_K(0.0);
    out->lyapunov = SYN_K(0.0);
    out->saturated = 0u;
}

/* actuators.clip_torque: the torque limited to +-limit, and whether it was */
static syn_real_t clip_torque(syn_real_t tau, syn_real_t limit, unsigned int flag,
                              unsigned int *saturated)
{
    if (tau > limit) {
        *saturated |= flag;
        return limit;
    }
    if (tau < -limit) {
        *saturated |= flag;
        return -limit;
    }
    return tau;
}

syn_status_t syn_step(syn_controller_t *controller, const syn_reference_t *reference,
                      const syn_measurement_t *measurement, syn_output_t *output)
{
    const syn_config_t *c;
    syn_memory_t m;
    syn_real_t tau_v, tau_omega, limit;
    if (output == 0) {
        return SYN_BAD_POINTER;
    }
    zero_output(output);
    if (controller == 0 || reference == 0 || measurement == 0) {
        return SYN_BAD_POINTER;
    }
    if (!syn_is_initialised(controller)) { /* never initialised, or its last init failed */
        return SYN_NOT_INITIALISED;
    }
    if (!syn_known_kind_(controller->config.kind)) { /* changed after syn_init */
        return SYN_BAD_KIND;
    }
    if (!(finite(reference->x_m) && finite(reference->y_m) && finite(reference->theta_rad)
          && finite(reference->v_m_s) && finite(reference->omega_rad_s)
          && finite(reference->dv_m_s2) && finite(reference->domega_rad_s2)
          && finite(measurement->x_m) && finite(measurement->y_m)
          && finite(measurement->theta_rad) && finite(measurement->v_m_s)
          && finite(measurement->omega_rad_s))) {
        return SYN_BAD_INPUT;
    }
    c = &controller->config;
    m = controller->memory; /* committed only when the output is finite */
    control_step(c, &m, reference, measurement, output, &tau_v, &tau_omega);
    if (!(finite(output->v_c_m_s) && finite(output->omega_c_rad_s) && finite(tau_v)
          && finite(tau_omega) && finite(output->lyapunov))) {
        zero_output(output);
        return SYN_BAD_OUTPUT;
    }
    output->tau_right_cmd_Nm = SYN_K(0.5) * (tau_v + tau_omega); /* models.wheel_torques */
    output->tau_left_cmd_Nm = SYN_K(0.5) * (tau_v - tau_omega);
    limit = c->max_wheel_torque_Nm;
    output->tau_right_Nm = clip_torque(output->tau_right_cmd_Nm, limit, SYN_SAT_RIGHT,
                                       &output->saturated);
    output->tau_left_Nm = clip_torque(output->tau_left_cmd_Nm, limit, SYN_SAT_LEFT,
                                      &output->saturated);
    controller->memory = m;
    return SYN_OK;
}
