/*
 * The paper's closed loop in plain C: the baseline bench/plain_c.py measures syntrack against.
 *
 * Per robot and step k, the work syntrack's compiled loop does for a compiled dynamic plant
 * (scalar_loop.simulate_one, closed_loop.control_period_at): a slip scheduled at k jumps the
 * pose; the torque noise d1, d2 is drawn (two uniform draws from the robot's PCG64 stream, as
 * disturbances.draw_torque_noise); the C library's controller (syn_step, double build: the
 * simulator's values bit for bit) gives the wheel torques; the position error is accumulated
 * into the whole and steady windows' metrics (metrics.accumulate) and the slip recovery
 * tracked; one RK4 step of eq. (9) corrected (models.step_dynamic_travel) with the inputs
 * held; the divergence check. The library's sources are included (one translation unit), so
 * the compiler may inline syn_step into the loop.
 *
 *     loop INPUT FIRST COUNT [POSITIONS]
 *
 * INPUT: the binary file bench/plain_c.py writes (layout in read_input); runs robots
 * FIRST .. FIRST + COUNT - 1 one after the other; POSITIONS: write robot FIRST's (x, y) per
 * step there (float64, (n_steps + 1, 2)). Prints "elapsed_s checksum robot_steps" (the
 * checksum, a sum of the steady RMSEs, keeps the work observable).
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime under -std=c99 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "../../c/src/syn_config.c"
#include "../../c/src/syn_controller.c"

#define N_REF 7
#define N_ACC 11
#define MAX_SPEED_M_S 1e3
#define MAX_TURN_RATE_RAD_S 1e4
#define MAX_POSITION_M 1e7

typedef struct {
    int64_t n_steps, n_robots, n_slips, steady_step, noise_enabled;
    double dt_s, slip_dx_m, slip_dy_m, recovery_threshold_m;
    double x0[5];
    double force_mean_N, torque_mean_Nm, half_width;
    double pp[7]; /* robot.py's packed RobotParams: m_c, d, R, l, M_v, M_w, max torque */
    int64_t *slip_steps;
    uint64_t *rng;   /* (n_robots, 4): state_hi, state_lo, inc_hi, inc_lo */
    double *ref;     /* (n_steps + 1, N_REF) */
} input_t;

static void *read_block(FILE *f, size_t size, size_t count)
{
    void *p = malloc(size * (count ? count : 1));
    if (p == NULL || fread(p, size, count, f) != count) {
        fprintf(stderr, "loop: input file too short\n");
        exit(2);
    }
    return p;
}

/* int64[5] header, double[4 + 5 + 3 + 7], int64 slip_steps[n_slips], uint64 rng[n][4],
 * double ref[n_steps + 1][7] */
static void read_input(const char *path, input_t *in)
{
    FILE *f = fopen(path, "rb");
    int64_t *h;
    double *d;
    if (f == NULL) {
        fprintf(stderr, "loop: cannot open %s\n", path);
        exit(2);
    }
    h = read_block(f, sizeof(int64_t), 5);
    in->n_steps = h[0];
    in->n_robots = h[1];
    in->n_slips = h[2];
    in->steady_step = h[3];
    in->noise_enabled = h[4];
    d = read_block(f, sizeof(double), 19);
    in->dt_s = d[0];
    in->slip_dx_m = d[1];
    in->slip_dy_m = d[2];
    in->recovery_threshold_m = d[3];
    for (int j = 0; j < 5; j++) {
        in->x0[j] = d[4 + j];
    }
    in->force_mean_N = d[9];
    in->torque_mean_Nm = d[10];
    in->half_width = d[11];
    for (int j = 0; j < 7; j++) {
        in->pp[j] = d[12 + j];
    }
    in->slip_steps = read_block(f, sizeof(int64_t), (size_t)in->n_slips);
    in->rng = read_block(f, sizeof(uint64_t), (size_t)in->n_robots * 4);
    in->ref = read_block(f, sizeof(double), (size_t)(in->n_steps + 1) * N_REF);
    fclose(f);
    free(h);
    free(d);
}

/* numpy's PCG64 (XSL-RR 128/64): pcg64.pcg64_next_uint64, then Generator.random() */
typedef struct { unsigned __int128 state, inc; } pcg64_t;

static inline double pcg64_next_double(pcg64_t *g)
{
    const unsigned __int128 mult =
        ((unsigned __int128)0x2360ED051FC65DA4ULL << 64) | 0x4385DF649FCCF645ULL;
    g->state = g->state * mult + g->inc;
    uint64_t hi = (uint64_t)(g->state >> 64), lo = (uint64_t)g->state;
    uint64_t xored = hi ^ lo;
    unsigned rot = (unsigned)(hi >> 58);
    uint64_t out = (xored >> rot) | (xored << ((64u - rot) & 63u));
    return (double)(out >> 11) * (1.0 / 9007199254740992.0);
}

/* metrics.accumulate */
static inline void accumulate(double *acc, double t_s, double step_s, double e_pos,
                              double e_theta, double tau_r, double tau_l, double tau_r_cmd,
                              double tau_l_cmd, int saturated)
{
    acc[0] += 1.0;
    acc[1] += e_pos * e_pos;
    if (e_pos > acc[2]) {
        acc[2] = e_pos;
    }
    acc[3] += e_theta * e_theta;
    if (step_s > 0.0) {
        double ae = fabs(e_pos), m, mc;
        acc[4] += ae * step_s;
        acc[5] += e_pos * e_pos * step_s;
        acc[6] += t_s * ae * step_s;
        acc[8] += (tau_r * tau_r + tau_l * tau_l) * step_s;
        m = fmax(fabs(tau_r), fabs(tau_l));
        if (m > acc[7]) {
            acc[7] = m;
        }
        mc = fmax(fabs(tau_r_cmd), fabs(tau_l_cmd));
        if (mc > acc[9]) {
            acc[9] = mc;
        }
        if (saturated) {
            acc[10] += step_s;
        }
    }
}

/* models.dynamic_rates: (x', y', theta', v', omega') */
static inline void rates(const double *p, double th, double v, double w, double tau_v,
                         double tau_w, double d1, double d2, double *k)
{
    double mcd = p[0] * p[1], r = p[2];
    k[0] = v * cos(th);
    k[1] = v * sin(th);
    k[2] = w;
    k[3] = (tau_v / r + mcd * w * w - d1) / p[4];
    k[4] = (p[3] / r * tau_w - mcd * v * w - d2) / p[5];
}

/* models.step_dynamic_travel, RK4 */
static inline void rk4(const double *p, double *s, double tau_v, double tau_w, double d1,
                       double d2, double dt)
{
    double k1[5], k2[5], k3[5], k4[5], h = 0.5 * dt, c = dt / 6.0;
    rates(p, s[2], s[3], s[4], tau_v, tau_w, d1, d2, k1);
    rates(p, s[2] + h * k1[2], s[3] + h * k1[3], s[4] + h * k1[4], tau_v, tau_w, d1, d2, k2);
    rates(p, s[2] + h * k2[2], s[3] + h * k2[3], s[4] + h * k2[4], tau_v, tau_w, d1, d2, k3);
    rates(p, s[2] + dt * k3[2], s[3] + dt * k3[3], s[4] + dt * k3[4], tau_v, tau_w, d1, d2,
          k4);
    for (int j = 0; j < 5; j++) {
        s[j] = s[j] + c * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    }
}

static int diverged(const double *s)
{
    for (int j = 0; j < 5; j++) {
        if (!isfinite(s[j])) {
            return 1;
        }
    }
    return fabs(s[3]) > MAX_SPEED_M_S || fabs(s[4]) > MAX_TURN_RATE_RAD_S
           || fabs(s[0]) > MAX_POSITION_M || fabs(s[1]) > MAX_POSITION_M;
}

/* One robot's run; returns its steady position RMSE (NaN if it diverged). */
static double run_robot(const input_t *in, const syn_controller_t *proto, int64_t i,
                        double *positions)
{
    syn_controller_t ctl = *proto;
    syn_reference_t r;
    syn_measurement_t m;
    syn_output_t out;
    double s[5], acc[2][N_ACC] = {{0}}, recovery_s = 0.0;
    const double *p = in->pp, dt = in->dt_s, w = in->half_width;
    const uint64_t *st = in->rng + 4 * i;
    pcg64_t g = {((unsigned __int128)st[0] << 64) | st[1],
                 ((unsigned __int128)st[2] << 64) | st[3]};
    int64_t next_slip = 0, pending = -1;
    for (int j = 0; j < 5; j++) {
        s[j] = in->x0[j];
    }
    for (int64_t k = 0; k <= in->n_steps; k++) {
        const double *row = in->ref + N_REF * k;
        int last = k == in->n_steps;
        double d1 = 0.0, d2 = 0.0, e_pos, step_s;
        if (next_slip < in->n_slips && in->slip_steps[next_slip] == k) {
            s[0] += in->slip_dx_m;
            s[1] += in->slip_dy_m;
            pending = next_slip++;
        }
        if (!last && in->noise_enabled) {
            double low1 = in->force_mean_N - w, low2 = in->torque_mean_Nm - w;
            d1 = low1 + ((in->force_mean_N + w) - low1) * pcg64_next_double(&g);
            d2 = low2 + ((in->torque_mean_Nm + w) - low2) * pcg64_next_double(&g);
        }
        r.x_m = row[0];
        r.y_m = row[1];
        r.theta_rad = row[2];
        r.v_m_s = row[3];
        r.omega_rad_s = row[4];
        r.dv_m_s2 = row[5];
        r.domega_rad_s2 = row[6];
        m.x_m = s[0];
        m.y_m = s[1];
        m.theta_rad = s[2];
        m.v_m_s = s[3];
        m.omega_rad_s = s[4];
        if (positions != NULL) {
            positions[2 * k] = s[0];
            positions[2 * k + 1] = s[1];
        }
        if (syn_step(&ctl, &r, &m, &out) != SYN_OK) {
            return NAN;
        }
        e_pos = hypot(r.x_m - s[0], r.y_m - s[1]);
        step_s = last ? 0.0 : dt;
        accumulate(acc[0], (double)k * dt, step_s, e_pos, out.e_theta_rad, out.tau_right_Nm,
                   out.tau_left_Nm, out.tau_right_cmd_Nm, out.tau_left_cmd_Nm,
                   out.saturated != 0);
        if (k >= in->steady_step) {
            accumulate(acc[1], (double)k * dt, step_s, e_pos, out.e_theta_rad,
                       out.tau_right_Nm, out.tau_left_Nm, out.tau_right_cmd_Nm,
                       out.tau_left_cmd_Nm, out.saturated != 0);
        }
        if (pending >= 0 && e_pos < in->recovery_threshold_m) { /* metrics.track_recovery */
            recovery_s += (double)(k - in->slip_steps[pending]) * dt;
            pending = -1;
        }
        if (last) {
            break;
        }
        rk4(p, s, out.tau_right_Nm + out.tau_left_Nm, out.tau_right_Nm - out.tau_left_Nm, d1,
            d2, dt);
        if (diverged(s)) {
            return NAN;
        }
    }
    return sqrt(acc[1][1] / acc[1][0]) + 0.0 * recovery_s;
}

int main(int argc, char **argv)
{
    input_t in;
    syn_config_t config;
    syn_controller_t proto;
    struct timespec t0, t1;
    double checksum = 0.0, *positions = NULL;
    int64_t first, count;
    if (argc < 4) {
        fprintf(stderr, "usage: loop INPUT FIRST COUNT [POSITIONS]\n");
        return 2;
    }
    read_input(argv[1], &in);
    first = atoll(argv[2]);
    count = atoll(argv[3]);
    if (first < 0 || count < 1 || first + count > in.n_robots) {
        fprintf(stderr, "loop: robots %lld..%lld not in the input's %lld\n", (long long)first,
                (long long)(first + count - 1), (long long)in.n_robots);
        return 2;
    }
    syn_config_default(&config);
    config.dt_s = in.dt_s;
    if (syn_init(&proto, &config) != SYN_OK) {
        fprintf(stderr, "loop: syn_init refused the config\n");
        return 2;
    }
    if (argc > 4) {
        positions = malloc(sizeof(double) * 2 * (size_t)(in.n_steps + 1));
    }
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int64_t i = first; i < first + count; i++) {
        checksum += run_robot(&in, &proto, i, i == first ? positions : NULL);
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (positions != NULL) {
        FILE *f = fopen(argv[4], "wb");
        if (f == NULL
            || fwrite(positions, sizeof(double), 2 * (size_t)(in.n_steps + 1), f)
                   != 2 * (size_t)(in.n_steps + 1)) {
            fprintf(stderr, "loop: cannot write %s\n", argv[4]);
            return 2;
        }
        fclose(f);
    }
    printf("%.9f %.17g %lld\n", (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec),
           checksum, (long long)(count * in.n_steps));
    return 0;
}
