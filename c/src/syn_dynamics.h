/*
 * The model's half of the inner loop (models.py): the wheel friction feedforward and the
 * inverse dynamics of eq. (9), which turns a law's accelerations into torques, in the
 * simulator's floating-point order. Internal, included by syn_controller.c only (static: a unity build that
 * includes the library's .c files, such as bench/plain_c/loop.c, needs no other file).
 */
#ifndef SYN_DYNAMICS_H
#define SYN_DYNAMICS_H

#include "syn_math.h"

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

#endif
