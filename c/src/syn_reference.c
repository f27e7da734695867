/*
 * Reference generators: the unicycle reference from a position's derivatives
 * (trajectories.unicycle_reference, including its rule where v_r = 0) and the paper's square
 * (26) and figure-eight (27) with their derivatives in closed form. The simulator evaluates
 * the same formulas through Taylor-mode jets, so these agree with it to rounding, not bit for
 * bit (the golden vectors carry the simulator's reference samples). The time is a double; the
 * float build reduces the phase w t to [-pi, pi] in double before sinf/cosf.
 */
#include "syntrack.h"
#include "syn_math.h"

#define SPEED_EPS_M_S SYN_K(1e-12)

syn_status_t syn_reference_from_derivatives(syn_reference_t *ref, syn_real_t x_m,
                                            syn_real_t y_m, const syn_real_t dx[3],
                                            const syn_real_t dy[3], syn_real_t *theta_hold_rad)
{
    syn_real_t x1, y1, x2, y2, x3, y3, v, v2, acc, cross12, dot12;
    if (ref == 0 || dx == 0 || dy == 0 || theta_hold_rad == 0) {
        return SYN_BAD_POINTER;
    }
    x1 = dx[0];
    y1 = dy[0];
    x2 = dx[1];
    y2 = dy[1];
    x3 = dx[2];
    y3 = dy[2];
    v = SYN_HYPOT(x1, y1);
    v2 = v * v;
    acc = SYN_HYPOT(x2, y2);
    cross12 = x1 * y2 - y1 * x2;
    dot12 = x1 * x2 + y1 * y2;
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
    return SYN_OK;
}

static syn_real_t sign(syn_real_t x)
{
    return x > SYN_K(0.0) ? SYN_K(1.0) : (x < SYN_K(0.0) ? SYN_K(-1.0) : SYN_K(0.0));
}

/* the phase k w t: double, the simulator's product; float, reduced in double to [-pi, pi] */
static syn_real_t phase(syn_real_t k, syn_real_t w, double t_s)
{
#if SYN_SINGLE
    double p = (double)(k * w) * t_s;
    return (syn_real_t)(p - 6.283185307179586 * floor(p / 6.283185307179586 + 0.5));
#else
    return k * w * t_s;
#endif
}

syn_status_t syn_reference_square(syn_reference_t *ref, syn_real_t a, syn_real_t w,
                                  double t_s, syn_real_t *theta_hold_rad)
{
    /* x = a |s| s, y = a |c| c with s = sin wt, c = cos wt (sign(s) constant between zeros) */
    syn_real_t wt = phase(SYN_K(1.0), w, t_s);
    syn_real_t s = SYN_SIN(wt), c = SYN_COS(wt);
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
    if (ref == 0) {
        return SYN_BAD_POINTER;
    }
    return syn_reference_from_derivatives(ref, a * SYN_FABS(s) * s, a * SYN_FABS(c) * c, dx, dy,
                                          theta_hold_rad);
}

syn_status_t syn_reference_figure_eight(syn_reference_t *ref, syn_real_t a, syn_real_t w,
                                        double t_s, syn_real_t *theta_hold_rad)
{
    /* x = a sin wt, y = a sin wt cos wt = (a / 2) sin 2wt */
    syn_real_t wt = phase(SYN_K(1.0), w, t_s), wt2 = phase(SYN_K(2.0), w, t_s);
    syn_real_t s = SYN_SIN(wt), c = SYN_COS(wt);
    syn_real_t s2 = SYN_SIN(wt2), c2 = SYN_COS(wt2);
    syn_real_t w2 = w * w, w3 = w2 * w;
    syn_real_t dx[3], dy[3];
    dx[0] = a * w * c;
    dx[1] = -a * w2 * s;
    dx[2] = -a * w3 * c;
    dy[0] = a * w * c2;
    dy[1] = SYN_K(-2.0) * a * w2 * s2;
    dy[2] = SYN_K(-4.0) * a * w3 * c2;
    if (ref == 0) {
        return SYN_BAD_POINTER;
    }
    return syn_reference_from_derivatives(ref, a * s, a * s * c, dx, dy, theta_hold_rad);
}
