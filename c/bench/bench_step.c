/* Time one syn_step: the paper's cascade on the figure-eight (reference and measurements
 * precomputed, so only syn_step is timed), each inner loop and shaping, best of 5 repeats of
 * N steps. Prints ns per step; with a path argument also writes them as JSON.
 * POSIX clock_gettime (the benchmark's only dependency beyond the library).
 * Compiled as C++ (`make -C c bench-cpp`) it times the same steps through the C++ wrapper,
 * syntrack::Controller::step (syntrack.hpp), instead of syn_step itself. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>

#include "syntrack.h"
#ifdef __cplusplus
#include "syntrack.hpp"
#define API "syntrack::Controller::step (C++)"
#else
#define API "syn_step"
#endif

#define N 20000
#define REPEATS 5

static syn_reference_t refs[N];
static syn_measurement_t meas[N];
static volatile syn_real_t sink;

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double time_kind(syn_kind_t kind, int shaped)
{
    syn_config_t c;
#ifndef __cplusplus
    syn_controller_t ctl;
    syn_output_t out;
#endif
    double best = 1e30;
    int r, k;
    syn_config_default(&c);
    c.kind = kind;
    c.shaping.enabled = shaped;
    c.shaping.max_accel_m_s2 = SYN_LITERAL(2.2);
    c.shaping.max_lateral_accel_m_s2 = SYN_LITERAL(4.0);
    c.max_wheel_torque_Nm = SYN_LITERAL(10.0);
    if (kind == SYN_KIND_SYNERGETIC_INTEGRAL || kind == SYN_KIND_SYNERGETIC_BOUNDED) {
        c.model.max_wheel_torque_Nm = SYN_LITERAL(10.0); /* anti-windup and the bound live */
    }
#ifdef __cplusplus
    syntrack::Controller ctl = syntrack::Controller::create(c);
    if (!ctl.ok()) {
        return -1.0;
    }
#else
    if (syn_init(&ctl, &c) != SYN_OK) {
        return -1.0;
    }
#endif
    for (r = 0; r < REPEATS; r++) {
        double t0 = now_s(), dt;
#ifdef __cplusplus
        ctl.reset();
        for (k = 0; k < N; k++) {
            sink = ctl.step(refs[k], meas[k]).torques_Nm[0];
        }
#else
        syn_reset(&ctl);
        for (k = 0; k < N; k++) {
            (void)syn_step(&ctl, &refs[k], &meas[k], &out);
            sink = out.tau_right_Nm;
        }
#endif
        dt = (now_s() - t0) / N * 1e9;
        if (dt < best) {
            best = dt;
        }
    }
    return best;
}

int main(int argc, char **argv)
{
#define KIND_(kind, name) kind,
    static const syn_kind_t kinds[] = {SYN_KINDS(KIND_)};
#undef KIND_
#define NAME_(kind, name) name,
    static const char *const names[] = {SYN_KINDS(NAME_)};
#undef NAME_
    syn_real_t hold = SYN_LITERAL(0.0);
    FILE *json = argc > 1 ? fopen(argv[1], "w") : 0;
    int k;
    size_t kind;
    for (k = 0; k < N; k++) { /* the robot 2 m off a figure-eight, drifting towards it */
        syn_real_t t = (syn_real_t)k * SYN_LITERAL(0.005);
        syn_reference_figure_eight(&refs[k], SYN_LITERAL(10.0), SYN_LITERAL(0.2), t, &hold);
        meas[k].x_m = refs[k].x_m + SYN_LITERAL(0.1);
        meas[k].y_m = refs[k].y_m + SYN_LITERAL(2.0) / (SYN_LITERAL(1.0) + t);
        meas[k].theta_rad = refs[k].theta_rad + SYN_LITERAL(0.05);
        meas[k].v_m_s = refs[k].v_m_s;
        meas[k].omega_rad_s = refs[k].omega_rad_s;
    }
    printf("%s, %s build, best of %d x %d steps:\n", API, SYN_SINGLE ? "float" : "double",
           REPEATS, N);
    if (json) {
        fprintf(json, "{\"precision\": \"%s\"", SYN_SINGLE ? "float" : "double");
    }
    for (kind = 0; kind < sizeof kinds / sizeof kinds[0]; kind++) {
        int shaped;
        for (shaped = 0; shaped <= 1; shaped++) {
            double ns = time_kind(kinds[kind], shaped);
            printf("  %-19s %-9s %7.1f ns\n", names[kind], shaped ? "shaped" : "", ns);
            if (json) {
                fprintf(json, ", \"%s%s_ns\": %.1f", names[kind], shaped ? "_shaped" : "", ns);
            }
        }
    }
    if (json) {
        fprintf(json, "}\n");
        fclose(json);
    }
    return 0;
}
