/*
 * The command the inner loop tracks, beyond the kinematic law: its rates v_c',
 * omega_c' (analytic, or a backward difference: dispatch.command_rates) and the command shaping
 * (shaping.py), in the simulator's floating-point order. Internal, included by syn_controller.c
 * only (static: a unity build that includes the library's .c files, such as
 * bench/plain_c/loop.c, needs no other file).
 */
#ifndef SYN_COMMAND_H
#define SYN_COMMAND_H

#include "syn_math.h"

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

#endif
