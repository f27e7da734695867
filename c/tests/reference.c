/*
 * The reference generators' documented behaviour: the simulator's rule where the reference
 * speed vanishes (trajectories.py: the heading of p'', else p''', else the held heading), so
 * the square at t = 0 heads along p'' whatever *theta_hold_rad holds, and the held value is
 * used only where p', p'' and p''' all vanish; and the time is a double, so a float build
 * keeps the phase of a run of hours (within 1e-4 of the amplitude of the double formula).
 */
#include <math.h>

#include "check.h"
#include "syntrack.h"

/* the simulator's samples at t = 0 (tests/vectors/paper-square.txt, row 0: a = 10 m,
 * w = 0.2 rad/s): theta_r = -pi/4 (p'' = 2 a w^2 (1, -1)), v_r' = 2 sqrt(2) a w^2 */
static void test_square_at_rest(void)
{
    static const double held[] = {0.0, 1.0, -2.5};
    double tol = SYN_SINGLE ? 1e-6 : 1e-15;
    unsigned int i;
    for (i = 0; i < sizeof held / sizeof held[0]; i++) {
        syn_reference_t r;
        syn_real_t hold = (syn_real_t)held[i];
        syn_status_t status = syn_reference_square(&r, SYN_LITERAL(10.0), SYN_LITERAL(0.2), 0.0,
                                                   &hold);
        check(status == SYN_OK && fabs((double)r.theta_rad + 0.7853981633974484) <= tol
              && r.v_m_s == 0 && r.omega_rad_s == 0 && r.domega_rad_s2 == 0
              && fabs((double)r.dv_m_s2 - 1.1313708498984762) <= tol * 2
              && fabs((double)r.x_m) <= tol && fabs((double)r.y_m - 10.0) <= tol * 10
              && hold == r.theta_rad,
              "the square at t = 0 with theta_hold = %g: theta %.17g (the simulator's -pi/4), "
              "dv %.17g, the hold updated", held[i], (double)r.theta_rad, (double)r.dv_m_s2);
    }
}

static void test_hold_where_every_derivative_vanishes(void)
{
    syn_real_t zero[3] = {SYN_LITERAL(0.0), SYN_LITERAL(0.0), SYN_LITERAL(0.0)};
    syn_real_t jerk[3] = {SYN_LITERAL(0.0), SYN_LITERAL(0.0), SYN_LITERAL(-1.0)};
    syn_reference_t r;
    syn_real_t hold = SYN_LITERAL(1.25);
    check(syn_reference_from_derivatives(&r, SYN_LITERAL(2.0), SYN_LITERAL(3.0), zero, zero,
                                         &hold) == SYN_OK
          && r.theta_rad == SYN_LITERAL(1.25) && hold == SYN_LITERAL(1.25) && r.v_m_s == 0
          && r.omega_rad_s == 0 && r.dv_m_s2 == 0 && r.domega_rad_s2 == 0 && r.x_m == 2,
          "p' = p'' = p''' = 0: the held heading, zero rates");
    check(syn_reference_from_derivatives(&r, SYN_LITERAL(2.0), SYN_LITERAL(3.0), jerk, zero,
                                         &hold) == SYN_OK
          && fabs((double)r.theta_rad - 3.141592653589793) <= 1e-6 && hold == r.theta_rad,
          "p' = p'' = 0, p''' != 0: the heading of p''' (%.9g), held from then on",
          (double)r.theta_rad);
}

/* the eight, x = a sin wt, y = a sin wt cos wt, at times of hours, against the formula in
 * double: a float time would be off by its ulp (4 ms at 36000 s) */
static void test_double_time(void)
{
    static const double times[] = {0.005, 3600.005, 36000.005, 100000.005, 1e6 + 0.005};
    double a = 10.0, w = 0.2, worst = 0.0;
    unsigned int i;
    for (i = 0; i < sizeof times / sizeof times[0]; i++) {
        syn_reference_t r;
        syn_real_t hold = SYN_LITERAL(0.0);
        double t = times[i], wt = (double)(syn_real_t)w * t, e;
        (void)syn_reference_figure_eight(&r, (syn_real_t)a, (syn_real_t)w, t, &hold);
        e = fabs((double)r.x_m - a * sin(wt)) + fabs((double)r.y_m - a * sin(wt) * cos(wt));
        if (e > worst || e != e) {
            worst = e;
        }
    }
    check(worst <= 1e-4 * a, "the eight at t up to 1e6 s: largest position error %.3g m "
          "(bound %.0e m)", worst, 1e-4 * a);
}

int main(void)
{
    printf("syntrack C library %s, %s build: reference generators\n", SYN_VERSION,
           SYN_SINGLE ? "float" : "double");
    test_square_at_rest();
    test_hold_where_every_derivative_vanishes();
    test_double_time();
    return done("reference generators (rest rule, held heading, double time)");
}
