/*
 * Reference generators: the unicycle reference from a position's derivatives
 * (trajectories.unicycle_reference, including its rule where v_r = 0) and the paper's square
 * (26) and figure-eight (27) with their derivatives in closed form. The simulator evaluates
 * the same formulas through Taylor-mode jets, so these agree with it to rounding, not bit for
 * bit (the golden vectors carry the simulator's reference samples).
 */
#include "syntrack.h"
#include "syn_math.h"

#define SPEED_EPS_M_S SYN_K(1e-12)

void syn_reference_from_derivatives(syn_reference_t *ref, syn_real_t x_m, syn_real_t y_m,
                                    const syn_real_t dx[3], const syn_real_t dy[3],
                                    syn_real_t *theta_hold_rad)
{
    syn_real_t x1 = dx[0], y1 = dy[0], x2 = dx[1], y2 = dy[1], x3 = dx[2], y3 = dy[2];
    syn_real_t v = SYN_HYPOT(x1, y1);
    syn_real_t v2 = v * v;
    syn_real_t acc = SYN_HYPOT(x2, y2);
    syn_real_t cross12 = x1 * y2 - y1 * x2;
    syn_real_t dot12 = x1 * x2 + y1 * y2;
    ref->x_m = x_m;
    ref->y_m = y_m;
    if (v > SPEED_EPS_M_S) {
        ref->theta_rad = SYN_ATAN2(y1, x1);
        ref->v_m_s = v;
        ref->omega_rad_s = cross12 / v2;
        ref->dv_m_s2 = dot12 / v;
        ref->domega_rad_s2 = (x1 * y3 - y1 * x3) / v2 - SYN_K(2.0) * cross12 * dot12 / (v2 * v2);
    } else if (acc > SPEED_EPS_M_S) { /* starting or stopping: the heading of p'' */
        syn_real_t stopping = dot12 < SYN_K(0.0) ? SYN_K(-1.0) : SYN_K(1.0);
        ref->theta_rad = SYN_ATAN2(stopping * y2, stopping * x2);
        ref->v_m_s = v;
        ref->omega_rad_s = (x2 * y3 - y2 * x3) / (SYN_K(2.0) * acc * acc);
        ref->dv_m_s2 = stopping * acc;
        ref->domega_rad_s2 = SYN_K(0.0);
    } else {
        ref->theta_rad = SYN_HYPOT(x3, y3) > SYN_K(0.0) ? SYN_ATAN2(y3, x3) : *theta_hold_rad;
        ref->v_m_s = v;
        ref->omega_rad_s = SYN_K(0.0);
        ref->dv_m_s2 = SYN_K(0.0);
        ref->domega_rad_s2 = SYN_K(0.0);
    }
    *theta_hold_rad = ref->theta_rad;
}

static syn_real_t sign(syn_real_t x)
{
    return x > SYN_K(0.0) ? SYN_K(1.0) : (x < SYN_K(0.0) ? SYN_K(-1.0) : SYN_K(0.0));
}

void syn_reference_square(syn_reference_t *ref, syn_real_t a, syn_real_t w, syn_real_t t_s,
                          syn_real_t *theta_hold_rad)
{
    /* x = a |s| s, y = a |c| c with s = sin wt, c = cos wt (sign(s) constant between zeros) */
    syn_real_t s = SYN_SIN(w * t_s), c = SYN_COS(w * t_s);
    /* |u| right-sided at u = 0 (jet.absolute): the sign of the first non-zero derivative */
    syn_real_t ss = s != SYN_K(0.0) ? sign(s) : sign(w * c);
    syn_real_t sc = c != SYN_K(0.0) ? sign(c) : sign(-w * s);
    syn_real_t w2 = w * w, w3 = w2 * w;
    syn_real_t dx[3], dy[3];
    dx[0] = SYN_K(2.0) * a * w * ss * s * c;
    dx[1] = SYN_K(2.0) * a * w2 * ss * (c * c - s * s);
    dx[2] = SYN_K(-8.0) * a * w3 * ss * s * c;
    dy[0] = SYN_K(-2.0) * a * w * sc * c * s;
    dy[1] = SYN_K(-2.0) * a * w2 * sc * (c * c - s * s);
    dy[2] = SYN_K(8.0) * a * w3 * sc * s * c;
    syn_reference_from_derivatives(ref, a * SYN_FABS(s) * s, a * SYN_FABS(c) * c, dx, dy,
                                   theta_hold_rad);
}

void syn_reference_figure_eight(syn_reference_t *ref, syn_real_t a, syn_real_t w,
                                syn_real_t t_s, syn_real_t *theta_hold_rad)
{
    /* x = a sin wt, y = a sin wt cos wt = (a / 2) sin 2wt */
    syn_real_t s = SYN_SIN(w * t_s), c = SYN_COS(w * t_s);
    syn_real_t s2 = SYN_SIN(SYN_K(2.0) * w * t_s), c2 = SYN_COS(SYN_K(2.0) * w * t_s);
    syn_real_t w2 = w * w, w3 = w2 * w;
    syn_real_t dx[3], dy[3];
    dx[0] = a * w * c;
    dx[1] = -a * w2 * s;
    dx[2] = -a * w3 * c;
    dy[0] = a * w * c2;
    dy[1] = SYN_K(-2.0) * a * w2 * s2;
    dy[2] = SYN_K(-4.0) * a * w3 * c2;
    syn_reference_from_derivatives(ref, a * s, a * s * c, dx, dy, theta_hold_rad);
}
