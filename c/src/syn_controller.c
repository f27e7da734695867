/*
 * One control period of the cascade, in the floating-point order of the simulator's kernels:
 * controllers/kinematic.py, dispatch.py (control_step, command_rates), shaping.py,
 * synergetic.py, baselines.py, synergetic_integral.py, synergetic_bounded.py, models.py
 * (inverse_dynamics, wheel_torques, body_torques, saturate) and the
 * torque limit of closed_loop.py (actuators.clip_torque). Each function below names the one
 * it mirrors; a change there must be made here too (the golden vectors catch a difference).
 */
#include "syn_angle.h"
#include "syn_internal.h"
#include "syn_math.h"

/* models.saturate: clip to [-limit, limit]; INFINITY leaves the value */
static syn_real_t saturate(syn_real_t value, syn_real_t limit)
{
    if (value > limit) {
        return limit;
    }
    if (value < -limit) {
        return -limit;
    }
    return value;
}

/* kinematic.kinematic_law_rates (with error_rates): v_c', omega_c' analytic (erratum 6) */
static void kinematic_law_rates(const syn_config_t *c, syn_real_t e_x, syn_real_t e_y,
                                syn_real_t e_theta, const syn_reference_t *r, syn_real_t v,
                                syn_real_t omega, syn_real_t *dv_c, syn_real_t *domega_c)
{
    syn_real_t de_x = -v + e_y * omega + r->v_m_s * SYN_COS(e_theta);
    syn_real_t de_y = -e_x * omega + r->v_m_s * SYN_SIN(e_theta);
    syn_real_t de_theta = r->omega_rad_s - omega;
    syn_real_t cs = SYN_COS(e_theta);
    syn_real_t sn = SYN_SIN(e_theta);
    *dv_c = r->dv_m_s2 * cs - r->v_m_s * sn * de_theta + c->k_x * de_x;
    *domega_c = r->domega_rad_s2
                + (r->dv_m_s2 * e_y + r->v_m_s * de_y + c->k_y * cs * de_theta) / c->k_theta;
}

/* shaping._rate */
static syn_real_t shaping_rate(syn_real_t error, syn_real_t kappa, syn_real_t limit)
{
    return limit < SYN_K(INFINITY) ? limit * SYN_TANH(kappa * error / limit) : kappa * error;
}

/* shaping.shaped_command: (v_s, omega_s, v_s', omega_s'); advances m's shaped command */
static void shaped_command(const syn_shaping_t *sh, syn_memory_t *m, syn_real_t dt_s,
                           syn_real_t *v_c, syn_real_t *omega_c, syn_real_t *dv_c,
                           syn_real_t *domega_c)
{
    syn_real_t v_s = m->shaped_v_m_s;
    syn_real_t omega_s = m->shaped_omega_rad_s;
    syn_real_t v_t = saturate(*v_c, sh->max_speed_m_s);
    syn_real_t omega_max = sh->max_turn_rate_rad_s;
    syn_real_t omega_t, dv, domega;
    if (sh->max_lateral_accel_m_s2 < SYN_K(INFINITY) && v_s != SYN_K(0.0)) {
        syn_real_t lateral = sh->max_lateral_accel_m_s2 / SYN_FABS(v_s);
        if (lateral < omega_max) { /* Python's min(omega_max, lateral) */
            omega_max = lateral;
        }
    }
    omega_t = saturate(*omega_c, omega_max);
    dv = shaping_rate(v_t - v_s, sh->bandwidth_rad_s, sh->max_accel_m_s2);
    domega = shaping_rate(omega_t - omega_s, sh->bandwidth_rad_s, sh->max_angular_accel_rad_s2);
    m->shaped_v_m_s = v_s + dt_s * dv;
    m->shaped_omega_rad_s = omega_s + dt_s * domega;
    *v_c = v_s;
    *omega_c = omega_s;
    *dv_c = dv;
    *domega_c = domega;
}

/* dispatch.command_rates: analytic, or a backward difference (0 at the first step) */
static void command_rates(const syn_config_t *c, syn_memory_t *m, syn_real_t e_x,
                          syn_real_t e_y, syn_real_t e_theta, const syn_reference_t *r,
                          syn_real_t v, syn_real_t omega, syn_real_t v_c, syn_real_t omega_c,
                          syn_real_t *dv_c, syn_real_t *domega_c)
{
    if (c->derivative == SYN_DERIVATIVE_ANALYTIC) {
        kinematic_law_rates(c, e_x, e_y, e_theta, r, v, omega, dv_c, domega_c);
        return;
    }
    *dv_c = SYN_K(0.0);
    *domega_c = SYN_K(0.0);
    if (m->has_prev) {
        *dv_c = (v_c - m->prev_v_c_m_s) / c->dt_s;
        *domega_c = (omega_c - m->prev_omega_c_rad_s) / c->dt_s;
    }
    m->prev_v_c_m_s = v_c;
    m->prev_omega_c_rad_s = omega_c;
    m->has_prev = 1;
}

/* baselines.pi_torques: PI loops plus feedforward; back-calculation against the model limit */
static void pi_torques(const syn_config_t *c, syn_memory_t *m, syn_real_t v, syn_real_t omega,
                       syn_real_t v_c, syn_real_t omega_c, syn_real_t ff_v, syn_real_t ff_omega,
                       syn_real_t *tau_v, syn_real_t *tau_omega)
{
    syn_real_t kp_v = c->pi.kp_v, kp_omega = c->pi.kp_omega;
    syn_real_t ki_v = c->pi.ki_v, ki_omega = c->pi.ki_omega;
    syn_real_t limit = c->model.max_wheel_torque_Nm;
    syn_real_t e_v = v_c - v;
    syn_real_t e_omega = omega_c - omega;
    syn_real_t tv = ff_v + kp_v * e_v + m->int_v_Nm;
    syn_real_t tw = ff_omega + kp_omega * e_omega + m->int_omega_Nm;
    syn_real_t right = SYN_K(0.5) * (tv + tw);
    syn_real_t left = SYN_K(0.5) * (tv - tw);
    syn_real_t right_sat = saturate(right, limit);
    syn_real_t left_sat = saturate(left, limit);
    syn_real_t sat_v = right_sat + left_sat;
    syn_real_t sat_omega = right_sat - left_sat;
    m->int_v_Nm += c->dt_s * (ki_v * e_v + (sat_v - tv) * ki_v / kp_v);
    m->int_omega_Nm += c->dt_s * (ki_omega * e_omega + (sat_omega - tw) * ki_omega / kp_omega);
    *tau_v = tv;
    *tau_omega = tw;
}

/* The model's wheel friction feedforward at this period's measured speeds
 * (models.friction_feedforward): computed once a period, before the law, and added by each
 * inverse_dynamics as models.with_friction_feedforward adds it; on = 0 without friction (then
 * nothing is added: the frictionless bits, zeros' signs included). */
typedef struct {
    int on;
    syn_real_t v_Nm, omega_Nm;
} friction_t;

/* One wheel's b phi' + c tanh(phi' / eps) [N m]; out of line (GCC, clang) so that the float
 * build has one copy of its own tanh here (flash: docs/deploy.md's Cortex-M4F table) */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static syn_real_t wheel_friction(syn_real_t b, syn_real_t c, syn_real_t phi)
{
    return b * phi + c * SYN_TANH(phi / SYN_COULOMB_SMOOTHING_RAD_S);
}

/* models.friction_feedforward: each wheel's friction (wheel_friction), summed and
 * differenced, at phi' from models.body_to_wheel */
static friction_t friction_feedforward(const syn_model_t *p, syn_real_t v, syn_real_t omega)
{
    syn_real_t b = p->viscous_Nm_s_rad, c = p->coulomb_Nm;
    syn_real_t f_right, f_left;
    friction_t f = {0, SYN_K(0.0), SYN_K(0.0)};
    if (b == SYN_K(0.0) && c == SYN_K(0.0)) {
        return f;
    }
    f_right = wheel_friction(b, c, (v + p->half_track_m * omega) / p->wheel_radius_m);
    f_left = wheel_friction(b, c, (v - p->half_track_m * omega) / p->wheel_radius_m);
    f.on = 1;
    f.v_Nm = f_right + f_left;
    f.omega_Nm = f_right - f_left;
    return f;
}

/* models.with_friction_feedforward: the torques plus the friction feedforward, if any */
static void add_friction(const friction_t *f, syn_real_t *tau_v, syn_real_t *tau_omega)
{
    if (f->on) {
        *tau_v = *tau_v + f->v_Nm;
        *tau_omega = *tau_omega + f->omega_Nm;
    }
}

/* models.inverse_dynamics: the torques that give (dv, domega) in eq. (9) with d = 0, the
 * model's wheel friction compensated */
static void inverse_dynamics(const syn_model_t *p, const friction_t *fr, syn_real_t v,
                             syn_real_t omega, syn_real_t dv, syn_real_t domega,
                             syn_real_t *tau_v, syn_real_t *tau_omega)
{
    syn_real_t mcd = p->chassis_mass_kg * p->com_offset_m;
    syn_real_t r = p->wheel_radius_m;
    syn_real_t r_over_l = r / p->half_track_m;
    *tau_v = r * p->linear_inertia_kg * dv - r * mcd * omega * omega;
    *tau_omega = r_over_l * p->angular_inertia_kgm2 * domega + r_over_l * mcd * v * omega;
    add_friction(fr, tau_v, tau_omega);
}

/* synergetic_integral.integral_accelerations: (v', omega') that put psi on T psi' + psi = 0,
 * with z' = e (integrating) or z' = 0 */
static void integral_accelerations(const syn_config_t *c, syn_real_t e_v, syn_real_t e_omega,
                                   syn_real_t psi_v, syn_real_t psi_omega, syn_real_t dv_c,
                                   syn_real_t domega_c, int integrating, syn_real_t *dv,
                                   syn_real_t *domega)
{
    if (integrating) {
        *dv = dv_c - c->synergetic_integral.lambda_v_rad_s * e_v
              - psi_v / c->synergetic_integral.T_v_s;
        *domega = domega_c - c->synergetic_integral.lambda_omega_rad_s * e_omega
                  - psi_omega / c->synergetic_integral.T_omega_s;
        return;
    }
    *dv = dv_c - psi_v / c->synergetic_integral.T_v_s;
    *domega = domega_c - psi_omega / c->synergetic_integral.T_omega_s;
}

/* synergetic_integral.fits: both wheel torques of (tau_v, tau_omega) within +-limit */
static int fits(syn_real_t tau_v, syn_real_t tau_omega, syn_real_t limit)
{
    return SYN_FABS(tau_v) + SYN_FABS(tau_omega) <= SYN_K(2.0) * limit;
}

/* synergetic_integral.integral_torques: the integral law; m's integrators z advance one step
 * (explicit Euler) unless anti-windup stops them */
static void integral_torques(const syn_config_t *c, syn_memory_t *m, const friction_t *fr,
                             syn_real_t v,
                             syn_real_t omega, syn_real_t v_c, syn_real_t omega_c,
                             syn_real_t dv_c, syn_real_t domega_c, syn_real_t *tau_v,
                             syn_real_t *tau_omega)
{
    /* integral_macro_variables: e and psi = e + lambda z */
    syn_real_t e_v = v - v_c;
    syn_real_t e_omega = omega - omega_c;
    syn_real_t psi_v = e_v + c->synergetic_integral.lambda_v_rad_s * m->int_v_Nm;
    syn_real_t psi_omega = e_omega + c->synergetic_integral.lambda_omega_rad_s * m->int_omega_Nm;
    syn_real_t dv, domega;
    integral_accelerations(c, e_v, e_omega, psi_v, psi_omega, dv_c, domega_c, 1, &dv, &domega);
    inverse_dynamics(&c->model, fr, v, omega, dv, domega, tau_v, tau_omega);
    if (c->synergetic_integral.anti_windup
        && !fits(*tau_v, *tau_omega, c->model.max_wheel_torque_Nm)) {
        integral_accelerations(c, e_v, e_omega, psi_v, psi_omega, dv_c, domega_c, 0, &dv,
                               &domega);
        inverse_dynamics(&c->model, fr, v, omega, dv, domega, tau_v, tau_omega);
        return;
    }
    m->int_v_Nm += c->dt_s * e_v;
    m->int_omega_Nm += c->dt_s * e_omega;
}

/* synergetic_bounded.bounded_feedback: phi(chi) [N m] for one wheel, room the distance from
 * the feedforward to the limit on the side -chi pushes, at least MIN_FEEDBACK_SHARE of it */
static syn_real_t bounded_feedback(syn_real_t ff_wheel, syn_real_t chi, syn_real_t limit,
                                   int rational)
{
    syn_real_t room = chi > SYN_K(0.0) ? limit + ff_wheel : limit - ff_wheel;
    syn_real_t least = SYN_K(0.1) * limit;
    if (least > room) { /* Python's max(room, least) */
        room = least;
    }
    if (rational) {
        return room * chi / (room + SYN_FABS(chi));
    }
    return room * SYN_TANH(chi / room);
}

/* synergetic_bounded.bounded_torques: the bounded law; with no limit in the model (INFINITY)
 * the integral law */
static void bounded_torques(const syn_config_t *c, syn_memory_t *m, const friction_t *fr,
                            syn_real_t v,
                            syn_real_t omega, syn_real_t v_c, syn_real_t omega_c,
                            syn_real_t dv_c, syn_real_t domega_c, syn_real_t *tau_v,
                            syn_real_t *tau_omega)
{
    const syn_model_t *p = &c->model;
    syn_real_t limit = p->max_wheel_torque_Nm;
    int rational = c->synergetic_integral.attractor == SYN_ATTRACTOR_RATIONAL;
    syn_real_t e_v, e_omega, psi_v, psi_omega, g_v, g_omega, fb_v, fb_omega;
    syn_real_t chi_right, chi_left, a_v, a_omega, ff_v, ff_omega, ff_right, ff_left;
    syn_real_t right, left;
    int integrating;
    if (limit == SYN_K(INFINITY)) {
        integral_torques(c, m, fr, v, omega, v_c, omega_c, dv_c, domega_c, tau_v, tau_omega);
        return;
    }
    e_v = v - v_c;
    e_omega = omega - omega_c;
    psi_v = e_v + c->synergetic_integral.lambda_v_rad_s * m->int_v_Nm;
    psi_omega = e_omega + c->synergetic_integral.lambda_omega_rad_s * m->int_omega_Nm;
    /* feedback_gains: R M_v / T_v, (R / l) M_w / T_w */
    g_v = p->wheel_radius_m * p->linear_inertia_kg / c->synergetic_integral.T_v_s;
    g_omega = p->wheel_radius_m / p->half_track_m * p->angular_inertia_kgm2
              / c->synergetic_integral.T_omega_s;
    fb_v = g_v * psi_v;
    fb_omega = g_omega * psi_omega;
    chi_right = SYN_K(0.5) * (fb_v + fb_omega); /* models.wheel_torques */
    chi_left = SYN_K(0.5) * (fb_v - fb_omega);
    integral_accelerations(c, e_v, e_omega, SYN_K(0.0), SYN_K(0.0), dv_c, domega_c, 1, &a_v,
                           &a_omega);
    inverse_dynamics(p, fr, v, omega, a_v, a_omega, &ff_v, &ff_omega);
    integrating = !c->synergetic_integral.anti_windup
                  || fits(ff_v - g_v * psi_v, ff_omega - g_omega * psi_omega, limit);
    if (!integrating) {
        inverse_dynamics(p, fr, v, omega, dv_c, domega_c, &ff_v, &ff_omega);
    } else {
        m->int_v_Nm += c->dt_s * e_v;
        m->int_omega_Nm += c->dt_s * e_omega;
    }
    ff_right = SYN_K(0.5) * (ff_v + ff_omega);
    ff_left = SYN_K(0.5) * (ff_v - ff_omega);
    right = ff_right - bounded_feedback(ff_right, chi_right, limit, rational);
    left = ff_left - bounded_feedback(ff_left, chi_left, limit, rational);
    *tau_v = right + left; /* models.body_torques */
    *tau_omega = right - left;
}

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

void syn_reset(syn_controller_t *controller)
{
    syn_memory_t zero = {0};
    if (controller != 0) {
        controller->memory = zero;
    }
}
