/*
 * The inner-loop torque laws with memory of their own: PI with back-calculation
 * (baselines.pi_torques), the integral synergetic law (synergetic_integral.py) and the bounded
 * one (synergetic_bounded.py), in the simulator's floating-point order; the memoryless laws'
 * accelerations are control_step's switch (syn_controller.c). Internal, included by
 * syn_controller.c only (static: a unity build that includes the library's .c files, such as
 * bench/plain_c/loop.c, needs no other file).
 */
#ifndef SYN_LAWS_H
#define SYN_LAWS_H

#include "syn_dynamics.h"
#include "syn_math.h"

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

#endif
