/*
 * The heading at any magnitude: a sweep of measured headings theta from 1e-3 to 1e9 rad (both
 * signs) against references theta_r near it and wrapped ones. e_theta must lie in (-pi, pi]
 * and within 1e-4 rad of the exact wrap of theta_r - theta (the inputs' values, reduced in
 * long double), and the pose error (which needs cos theta, sin theta) within 1e-4 m of the
 * exact one. In the float build every sinf/cosf/sincosf/tanf the library calls is wrapped
 * (-Wl,--wrap) and its argument must stay within [-4, 4] (the library has its own sine and
 * cosine, so there is none): newlib's large-angle reduction is unreachable. The float build's
 * own sine and cosine are checked against long double on [-200, 200] rad, its tanh on
 * [-12, 12].
 */
#include <math.h>
#include <string.h>

#include "check.h"
#include "syntrack.h"
#include "../src/syn_math.h" /* the float build's own sine and cosine */

#define TWO_PI_L 6.283185307179586476925286766559005768L
#define PI_L 3.141592653589793238462643383279502884L
#define TOL 1e-4
#define ARG_BOUND 4.0

#if SYN_SINGLE
static double largest_arg; /* the largest |argument| of a trigonometric call */
static long n_trig_calls;
float __real_sinf(float x);
float __real_cosf(float x);
float __real_tanf(float x);
void __real_sincosf(float x, float *s, float *c);
float __wrap_sinf(float x);
float __wrap_cosf(float x);
float __wrap_tanf(float x);
void __wrap_sincosf(float x, float *s, float *c);

static void seen(float x)
{
    double a = fabs((double)x);
    n_trig_calls++;
    if (a > largest_arg || a != a) {
        largest_arg = a;
    }
}
float __wrap_sinf(float x)
{
    seen(x);
    return __real_sinf(x);
}
float __wrap_cosf(float x)
{
    seen(x);
    return __real_cosf(x);
}
float __wrap_tanf(float x)
{
    seen(x);
    return __real_tanf(x);
}
void __wrap_sincosf(float x, float *s, float *c)
{
    seen(x);
    __real_sincosf(x, s, c);
}
#endif

/* the exact wrap to (-pi, pi] of a - b, from each value's exact remainder */
static long double exact_wrap(long double a, long double b)
{
    long double d = remainderl(remainderl(a, TWO_PI_L) - remainderl(b, TWO_PI_L), TWO_PI_L);
    return d <= -PI_L ? d + TWO_PI_L : d;
}

static double circular_distance(double a, long double b)
{
    return fabs((double)remainderl((long double)a - b, TWO_PI_L));
}

int main(void)
{
    static const double near[] = {0.0, 1e-6, 1e-3, 0.5, -0.5, 3.0, -3.1, 3.14159, -3.14159,
                                  6.5, -20.0, 1e3};
    static const double wrapped[] = {0.0, 0.7, -2.9, 3.1415925, -3.1415925, 1.5707964};
    syn_config_t c;
    syn_controller_t ctl;
    int decade;
    printf("syntrack C library %s, %s build: heading sweep\n", SYN_VERSION,
           SYN_SINGLE ? "float" : "double");
    syn_config_default(&c);
    c.kind = SYN_KIND_KINEMATIC;
    check(syn_init(&ctl, &c) == SYN_OK, "init");
    for (decade = -3; decade <= 9; decade++) {
        double worst_theta = 0.0, worst_pose = 0.0;
        int out_of_range = 0, step, sign, j;
        for (step = 0; step < 40; step++) { /* 40 headings a decade, both signs */
            for (sign = -1; sign <= 1; sign += 2) {
                syn_real_t theta = (syn_real_t)(sign * pow(10.0, decade + step / 40.0));
                for (j = 0; j < (int)(sizeof near / sizeof near[0] + sizeof wrapped
                                      / sizeof wrapped[0]); j++) {
                    int n_near = (int)(sizeof near / sizeof near[0]);
                    syn_real_t theta_r = j < n_near ? (syn_real_t)((double)theta + near[j])
                                                    : (syn_real_t)wrapped[j - n_near];
                    syn_reference_t r = {SYN_LITERAL(1.0), SYN_LITERAL(0.5), theta_r,
                                         SYN_LITERAL(1.0), SYN_LITERAL(0.0), SYN_LITERAL(0.0),
                                         SYN_LITERAL(0.0)};
                    syn_measurement_t s = {SYN_LITERAL(0.0), SYN_LITERAL(0.0), theta,
                                           SYN_LITERAL(0.0), SYN_LITERAL(0.0)};
                    syn_output_t o;
                    long double exact = exact_wrap(theta_r, theta);
                    long double th = remainderl(theta, TWO_PI_L);
                    double e, e_x = (double)(cosl(th) + 0.5L * sinl(th));
                    double e_y = (double)(-sinl(th) + 0.5L * cosl(th));
                    if (syn_step(&ctl, &r, &s, &o) != SYN_OK) {
                        out_of_range++;
                        continue;
                    }
                    e = (double)o.e_theta_rad;
                    if (!(e > -3.141592653589793 && e <= (double)(float)3.141592653589793)) {
                        out_of_range++;
                    }
                    if (circular_distance(e, exact) > worst_theta || e != e) {
                        worst_theta = circular_distance(e, exact);
                    }
                    e = fabs((double)o.e_x_m - e_x) + fabs((double)o.e_y_m - e_y);
                    if (e > worst_pose || e != e) {
                        worst_pose = e;
                    }
                }
            }
        }
        check(out_of_range == 0 && worst_theta <= TOL && worst_pose <= TOL,
              "|theta| in [1e%d, 1e%d): %d e_theta outside (-pi, pi], largest error %.3g rad "
              "(bound %.0e), pose error %.3g m", decade, decade + 1, out_of_range, worst_theta,
              TOL, worst_pose);
    }
#if SYN_SINGLE
    check(largest_arg <= ARG_BOUND,
          "%ld libm trigonometric calls, largest |argument| %.3g (bound %.0f)", n_trig_calls,
          largest_arg, ARG_BOUND);
    {
        double worst = 0.0;
        int i;
        for (i = -2000000; i <= 2000000; i++) {
            float x = (float)i * 1e-4f;
            double e = fabs((double)syn_sinf(x) - (double)sinl(x))
                       + fabs((double)syn_cosf(x) - (double)cosl(x));
            if (e > worst || e != e) {
                worst = e;
            }
        }
        check(worst <= 4e-7, "syn_sinf, syn_cosf on [-200, 200] rad: largest error %.3g "
              "(bound 4e-07: 2 ulp of 1 each)", worst);
    }
    {
        double worst = 0.0; /* relative */
        int i;
        for (i = -1000000; i <= 1000000; i++) {
            float x = (float)i * 1.2e-5f;
            double exact = (double)tanhl(x);
            double e = x == 0.0f ? fabs((double)syn_tanhf(x))
                                 : fabs((double)syn_tanhf(x) - exact) / fabs(exact);
            if (e > worst || e != e) {
                worst = e;
            }
        }
        check(worst <= 5e-7 && syn_tanhf(1e30f) == 1.0f && syn_tanhf(-INFINITY) == -1.0f
              && syn_tanhf(1e-30f) == 1e-30f,
              "syn_tanhf on [-12, 12]: largest relative error %.3g (bound 5e-07: 4 ulp)", worst);
    }
    {
        syn_reference_t r;
        syn_real_t hold = SYN_LITERAL(0.0);
        largest_arg = 0.0;
        (void)syn_reference_figure_eight(&r, SYN_LITERAL(10.0), SYN_LITERAL(0.2), 1e7, &hold);
        (void)syn_reference_square(&r, SYN_LITERAL(10.0), SYN_LITERAL(0.2), 1e7, &hold);
        check(largest_arg <= ARG_BOUND, "the reference generators at t = 1e7 s: largest "
              "|argument| %.3g (bound %.0f)", largest_arg, ARG_BOUND);
    }
#endif
    return done("heading sweep (e_theta, pose error, trigonometric arguments)");
}
