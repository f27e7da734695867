/*
 * The C library's tests: every golden-vector file given (written by `syntrack export-vectors`
 * from the numba simulator) replayed step by step, and unit tests of the API (validation,
 * non-finite input and output, reset, reentrancy, the reference generators).
 *
 * Double build: every output and memory value within REL_TOL_DOUBLE of the simulator's,
 * relative (|c - g| <= 1e-12 |g|; a value the simulator has as 0 must be 0); the largest
 * difference in ulp is printed. Float build: each column within FLOAT_TOL of that column's
 * largest magnitude in the file (a bound on the error relative to the signal's scale), and a
 * saturation flag may differ only where the commanded torque is that close to the limit.
 *
 * Rows that follow one another (k, k + 1) carry the C controller's own memory; at a gap the
 * memory is loaded from the file (the rows then start from the simulator's memory).
 * Prints "N passed, N failed"; exits 1 when any failed. `runner --csv FILE vectors...` also
 * writes one row per vector file (file, precision, rows, values, identical, max_error:
 * relative (double) or error/column scale (float), max_ulp (double), passed).
 */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "syntrack.h"

#define REL_TOL_DOUBLE 1e-12
#define FLOAT_TOL 2e-4
#define MAX_ROWS 4096
#define N_REF 7
#define N_MEAS 5
#define N_MEM 8
#define N_OUT 11
#define N_COLS (1 + N_REF + N_MEAS + N_MEM + N_OUT + N_MEM)

static int passed, failed;
static FILE *csv; /* --csv FILE: one row per vector file */
static const char *out_names[N_OUT] = {
    "e_x", "e_y", "e_theta", "v_c", "omega_c", "tau_right_cmd", "tau_left_cmd",
    "tau_right", "tau_left", "lyapunov", "saturated"};
static const char *mem_names[N_MEM] = {
    "prev_v_c", "prev_omega_c", "has_prev", "int_v", "int_omega", "shaped_v", "shaped_omega",
    "shaped_init"};

static void report(int ok, const char *what, const char *detail)
{
    if (ok) {
        passed++;
        printf("PASS %s%s%s\n", what, detail[0] ? ": " : "", detail);
    } else {
        failed++;
        printf("FAIL %s%s%s\n", what, detail[0] ? ": " : "", detail);
    }
}

/* ---- config fields by name (the names export-vectors and export-c write) ---- */
typedef struct {
    const char *name;
    size_t offset;
    int is_int;
} field_t;

#define REAL_FIELD(name, member) {name, offsetof(syn_config_t, member), 0}
#define INT_FIELD(name, member) {name, offsetof(syn_config_t, member), 1}
static const field_t fields[] = {
    INT_FIELD("kind", kind),
    REAL_FIELD("dt_s", dt_s),
    REAL_FIELD("k_x", k_x),
    REAL_FIELD("k_y", k_y),
    REAL_FIELD("k_theta", k_theta),
    INT_FIELD("derivative", derivative),
#define GAIN_FIELD_(group, member, is_int) \
    {#group "." #member, offsetof(syn_config_t, group.member), is_int},
    SYN_GAIN_FIELDS(GAIN_FIELD_)
#undef GAIN_FIELD_
    REAL_FIELD("model.chassis_mass_kg", model.chassis_mass_kg),
    REAL_FIELD("model.com_offset_m", model.com_offset_m),
    REAL_FIELD("model.wheel_radius_m", model.wheel_radius_m),
    REAL_FIELD("model.half_track_m", model.half_track_m),
    REAL_FIELD("model.linear_inertia_kg", model.linear_inertia_kg),
    REAL_FIELD("model.angular_inertia_kgm2", model.angular_inertia_kgm2),
    REAL_FIELD("model.max_wheel_torque_Nm", model.max_wheel_torque_Nm),
    REAL_FIELD("model.viscous_Nm_s_rad", model.viscous_Nm_s_rad),
    REAL_FIELD("model.coulomb_Nm", model.coulomb_Nm),
    INT_FIELD("shaping.enabled", shaping.enabled),
    REAL_FIELD("shaping.max_speed_m_s", shaping.max_speed_m_s),
    REAL_FIELD("shaping.max_turn_rate_rad_s", shaping.max_turn_rate_rad_s),
    REAL_FIELD("shaping.max_accel_m_s2", shaping.max_accel_m_s2),
    REAL_FIELD("shaping.max_angular_accel_rad_s2", shaping.max_angular_accel_rad_s2),
    REAL_FIELD("shaping.bandwidth_rad_s", shaping.bandwidth_rad_s),
    REAL_FIELD("shaping.max_lateral_accel_m_s2", shaping.max_lateral_accel_m_s2),
    REAL_FIELD("max_wheel_torque_Nm", max_wheel_torque_Nm),
};
#define N_FIELDS (sizeof fields / sizeof fields[0])

static int set_field(syn_config_t *c, const char *name, double value)
{
    size_t i;
    for (i = 0; i < N_FIELDS; i++) {
        if (strcmp(fields[i].name, name) == 0) {
            char *base = (char *)c + fields[i].offset;
            if (fields[i].is_int) {
                int v = (int)value;
                memcpy(base, &v, sizeof v);
            } else {
                syn_real_t v = (syn_real_t)value;
                memcpy(base, &v, sizeof v);
            }
            return 1;
        }
    }
    return 0;
}

/* ---- memory <-> numbers, in the simulator's order (layout.py S_*) ---- */
static void memory_to(const syn_memory_t *m, double out[N_MEM])
{
    out[0] = (double)m->prev_v_c_m_s;
    out[1] = (double)m->prev_omega_c_rad_s;
    out[2] = (double)m->has_prev;
    out[3] = (double)m->int_v_Nm;
    out[4] = (double)m->int_omega_Nm;
    out[5] = (double)m->shaped_v_m_s;
    out[6] = (double)m->shaped_omega_rad_s;
    out[7] = (double)m->shaped_init;
}

static void memory_from(syn_memory_t *m, const double in[N_MEM])
{
    m->prev_v_c_m_s = (syn_real_t)in[0];
    m->prev_omega_c_rad_s = (syn_real_t)in[1];
    m->has_prev = in[2] != 0.0;
    m->int_v_Nm = (syn_real_t)in[3];
    m->int_omega_Nm = (syn_real_t)in[4];
    m->shaped_v_m_s = (syn_real_t)in[5];
    m->shaped_omega_rad_s = (syn_real_t)in[6];
    m->shaped_init = in[7] != 0.0;
}

static void output_to(const syn_output_t *o, double out[N_OUT])
{
    out[0] = (double)o->e_x_m;
    out[1] = (double)o->e_y_m;
    out[2] = (double)o->e_theta_rad;
    out[3] = (double)o->v_c_m_s;
    out[4] = (double)o->omega_c_rad_s;
    out[5] = (double)o->tau_right_cmd_Nm;
    out[6] = (double)o->tau_left_cmd_Nm;
    out[7] = (double)o->tau_right_Nm;
    out[8] = (double)o->tau_left_Nm;
    out[9] = (double)o->lyapunov;
    out[10] = (double)o->saturated;
}

/* distance in units in the last place (double) */
static double ulps(double a, double b)
{
    long long ia, ib;
    if (a == b) {
        return 0.0;
    }
    memcpy(&ia, &a, sizeof a);
    memcpy(&ib, &b, sizeof b);
    if (ia < 0) {
        ia = (long long)0x8000000000000000ULL - ia;
    }
    if (ib < 0) {
        ib = (long long)0x8000000000000000ULL - ib;
    }
    return fabs((double)ia - (double)ib);
}

typedef struct {
    char scenario[128];
    char trajectory[32];
    double amplitude_m, frequency_rad_s;
    double dt_s; /* the file's, a double (a float build's config has it rounded) */
    syn_config_t config;
    int n_rows;
    double (*rows)[N_COLS];
} vectors_t;

static int read_vectors(const char *path, vectors_t *v, char *err, size_t n_err)
{
    FILE *f = fopen(path, "r");
    char line[4096];
    memset(&v->config, 0, sizeof v->config);
    v->n_rows = 0;
    v->dt_s = 0.0;
    strcpy(v->scenario, "?");
    strcpy(v->trajectory, "none");
    if (!f) {
        snprintf(err, n_err, "cannot open %s", path);
        return 0;
    }
    while (fgets(line, sizeof line, f)) {
        char key[128];
        if (line[0] == '#' || line[0] == '\n') {
            continue;
        }
        if (strncmp(line, "row ", 4) == 0) {
            char *p = line + 4, *end;
            int j;
            if (v->n_rows >= MAX_ROWS) {
                snprintf(err, n_err, "more than %d rows", MAX_ROWS);
                fclose(f);
                return 0;
            }
            for (j = 0; j < N_COLS; j++) {
                v->rows[v->n_rows][j] = strtod(p, &end);
                if (end == p) {
                    snprintf(err, n_err, "row %d: %d numbers, expected %d", v->n_rows, j, N_COLS);
                    fclose(f);
                    return 0;
                }
                p = end;
            }
            v->n_rows++;
        } else if (strncmp(line, "config ", 7) == 0) {
            char value[128];
            if (sscanf(line + 7, "%127s %127s", key, value) != 2
                || !set_field(&v->config, key, strtod(value, 0))) {
                snprintf(err, n_err, "unknown config line: %.200s", line);
                fclose(f);
                return 0;
            }
            if (strcmp(key, "dt_s") == 0) {
                v->dt_s = strtod(value, 0);
            }
        } else if (strncmp(line, "scenario ", 9) == 0) {
            sscanf(line + 9, "%127s", v->scenario);
        } else if (strncmp(line, "trajectory ", 11) == 0) {
            if (sscanf(line + 11, "%31s %lf %lf", v->trajectory, &v->amplitude_m,
                       &v->frequency_rad_s) < 1) {
                strcpy(v->trajectory, "none");
            }
        }
    }
    fclose(f);
    return 1;
}

/* Replay one file; returns 1 if every checked value is within the bound. */
static int replay(const vectors_t *v, const char *name, char *detail, size_t n_detail)
{
    syn_controller_t ctl;
    syn_status_t status = syn_init(&ctl, &v->config);
    double scale[N_OUT + N_MEM];
    double worst = 0.0, worst_ulps = 0.0;
    int worst_col = -1, worst_row = -1, bad = 0, i, j, exact = 0, checked = 0;
    long long prev_k = -2;
    if (status != SYN_OK) {
        snprintf(detail, n_detail, "syn_init refused the config: %s", syn_status_name(status));
        return 0;
    }
    for (j = 0; j < N_OUT + N_MEM; j++) { /* each column's largest magnitude (float bound) */
        scale[j] = 1e-30;
        for (i = 0; i < v->n_rows; i++) {
            double g = fabs(v->rows[i][1 + N_REF + N_MEAS + N_MEM + j]);
            if (g > scale[j]) {
                scale[j] = g;
            }
        }
    }
    for (i = 0; i < v->n_rows; i++) {
        const double *row = v->rows[i];
        long long k = (long long)row[0];
        syn_reference_t r;
        syn_measurement_t s;
        syn_output_t o;
        double got[N_OUT + N_MEM];
        r.x_m = (syn_real_t)row[1];
        r.y_m = (syn_real_t)row[2];
        r.theta_rad = (syn_real_t)row[3];
        r.v_m_s = (syn_real_t)row[4];
        r.omega_rad_s = (syn_real_t)row[5];
        r.dv_m_s2 = (syn_real_t)row[6];
        r.domega_rad_s2 = (syn_real_t)row[7];
        s.x_m = (syn_real_t)row[8];
        s.y_m = (syn_real_t)row[9];
        s.theta_rad = (syn_real_t)row[10];
        s.v_m_s = (syn_real_t)row[11];
        s.omega_rad_s = (syn_real_t)row[12];
        if (k != prev_k + 1) {
            memory_from(&ctl.memory, row + 1 + N_REF + N_MEAS);
        }
        prev_k = k;
        status = syn_step(&ctl, &r, &s, &o);
        if (status != SYN_OK) {
            snprintf(detail, n_detail, "step %lld: %s", k, syn_status_name(status));
            return 0;
        }
        output_to(&o, got);
        memory_to(&ctl.memory, got + N_OUT);
        for (j = 0; j < N_OUT + N_MEM; j++) {
            double g = row[1 + N_REF + N_MEAS + N_MEM + j], c = got[j], err;
            checked++;
            if (c == g) {
                exact++;
                continue;
            }
            if (!SYN_SINGLE) {
                err = fabs(c - g) / fabs(g);
                if (ulps(c, g) > worst_ulps) {
                    worst_ulps = ulps(c, g);
                }
                if (!(err <= REL_TOL_DOUBLE)) {
                    bad++;
                }
            } else if (j == 10) { /* a flag: only where the torque is at the limit */
                double limit = (double)v->config.max_wheel_torque_Nm;
                double near_r = fabs(fabs(row[1 + N_REF + N_MEAS + N_MEM + 5]) - limit);
                double near_l = fabs(fabs(row[1 + N_REF + N_MEAS + N_MEM + 6]) - limit);
                err = 0.0;
                if (!(near_r <= FLOAT_TOL * scale[5] || near_l <= FLOAT_TOL * scale[6])) {
                    bad++;
                    err = 1.0;
                }
            } else {
                err = fabs(c - g) / scale[j];
                if (!(err <= FLOAT_TOL)) {
                    bad++;
                }
            }
            if (err > worst || err != err) {
                worst = err;
                worst_col = j;
                worst_row = (int)k;
            }
        }
    }
    {
        const char *col = worst_col < 0 ? "-"
                          : (worst_col < N_OUT ? out_names[worst_col]
                                               : mem_names[worst_col - N_OUT]);
        if (SYN_SINGLE) {
            snprintf(detail, n_detail,
                     "%d rows, %d values, %d identical, largest error/column scale %.3g "
                     "(bound %.0e) at %s, step %d", v->n_rows, checked, exact, worst, FLOAT_TOL,
                     col, worst_row);
        } else {
            snprintf(detail, n_detail,
                     "%d rows, %d values, %d identical, largest relative error %.3g "
                     "(bound %.0e) at %s, step %d, largest %.0f ulp", v->n_rows, checked,
                     exact, worst, REL_TOL_DOUBLE, col, worst_row, worst_ulps);
        }
        if (csv) {
            fprintf(csv, "%s,%s,%d,%d,%d,%.3g,%.0f,%d\n", name, SYN_SINGLE ? "float" : "double",
                    v->n_rows, checked, exact, worst, worst_ulps, bad == 0);
        }
    }
    return bad == 0;
}

/* The generators against the simulator's reference samples in the file. */
static void check_generator(const vectors_t *v, const char *name)
{
    double worst = 0.0, tol = SYN_SINGLE ? 1e-4 : 1e-9;
    syn_real_t hold = SYN_LITERAL(0.0);
    int i, j;
    char what[256], detail[128];
    if (strcmp(v->trajectory, "square") != 0 && strcmp(v->trajectory, "figure-eight") != 0) {
        return;
    }
    for (i = 0; i < v->n_rows; i++) {
        syn_reference_t r;
        double got[N_REF], scale = v->amplitude_m;
        double t = v->rows[i][0] * v->dt_s; /* t_k = k dt in double, as the header says */
        if (strcmp(v->trajectory, "square") == 0) {
            syn_reference_square(&r, (syn_real_t)v->amplitude_m, (syn_real_t)v->frequency_rad_s,
                                 t, &hold);
        } else {
            syn_reference_figure_eight(&r, (syn_real_t)v->amplitude_m,
                                       (syn_real_t)v->frequency_rad_s, t, &hold);
        }
        got[0] = (double)r.x_m;
        got[1] = (double)r.y_m;
        got[2] = (double)r.theta_rad;
        got[3] = (double)r.v_m_s;
        got[4] = (double)r.omega_rad_s;
        got[5] = (double)r.dv_m_s2;
        got[6] = (double)r.domega_rad_s2;
        for (j = 0; j < N_REF; j++) {
            double g = v->rows[i][1 + j];
            double e = fabs(got[j] - g);
            if (j == 2) { /* headings: the angle between them */
                e = fabs(remainder(got[j] - g, 2.0 * 3.141592653589793));
            }
            e /= (j == 0 || j == 1) ? scale : (1.0 + fabs(g));
            if (e > worst || e != e) {
                worst = e;
            }
        }
    }
    snprintf(what, sizeof what, "%s: syn_reference_%s against the simulator's samples", name,
             v->trajectory);
    snprintf(detail, sizeof detail, "largest error %.3g (bound %.0e)", worst, tol);
    report(worst <= tol, what, detail);
}

/* ---- unit tests of the API ---- */
static void test_validation(void)
{
    syn_config_t c;
    syn_controller_t ctl;
    int ok = 1;
    syn_config_default(&c);
    ok &= syn_init(&ctl, &c) == SYN_OK;
    c.k_y = SYN_LITERAL(-1.0);
    ok &= syn_init(&ctl, &c) == SYN_BAD_K_Y && strcmp(syn_status_name(SYN_BAD_K_Y), "k_y") == 0;
    c.k_x = SYN_LITERAL(NAN);
    ok &= syn_init(&ctl, &c) == SYN_BAD_K_X; /* the first bad field is named */
    syn_config_default(&c);
    c.model.wheel_radius_m = SYN_LITERAL(0.0);
    ok &= syn_init(&ctl, &c) == SYN_BAD_MODEL_WHEEL_RADIUS;
    syn_config_default(&c);
    c.kind = (syn_kind_t)7;
    ok &= syn_init(&ctl, &c) == SYN_BAD_KIND;
    c.kind = (syn_kind_t)-1;
    ok &= syn_init(&ctl, &c) == SYN_BAD_KIND;
    c.kind = (syn_kind_t)33; /* beyond SYN_KIND_BIT's 32 codes */
    ok &= syn_init(&ctl, &c) == SYN_BAD_KIND;
    syn_config_default(&c);
    c.shaping.enabled = 1;
    c.shaping.bandwidth_rad_s = SYN_LITERAL(400.0); /* 400 * 0.005 = 2: unstable */
    ok &= syn_init(&ctl, &c) == SYN_BAD_SHAPING_BANDWIDTH;
    c.shaping.bandwidth_rad_s = SYN_LITERAL(100.0);
    c.derivative = SYN_DERIVATIVE_FINITE_DIFFERENCE;
    ok &= syn_init(&ctl, &c) == SYN_BAD_SHAPING_WITH_FINITE_DIFFERENCE;
    syn_config_default(&c);
    c.max_wheel_torque_Nm = SYN_LITERAL(0.0);
    ok &= syn_init(&ctl, &c) == SYN_BAD_MAX_WHEEL_TORQUE;
    c.max_wheel_torque_Nm = SYN_LITERAL(INFINITY);
    c.kind = SYN_KIND_PI;
    c.pi.feedforward = 0;
    c.derivative = SYN_DERIVATIVE_FINITE_DIFFERENCE;
    ok &= syn_init(&ctl, &c) == SYN_BAD_PI_FINITE_DIFFERENCE_WITHOUT_FEEDFORWARD;
    ok &= syn_init(0, &c) == SYN_BAD_POINTER;
    syn_config_default(&c); /* the integral kinds: their gains, flag and attractor */
    c.kind = SYN_KIND_SYNERGETIC_INTEGRAL;
    c.synergetic_integral.attractor = 5; /* the integral kind has no attractor */
    ok &= syn_init(&ctl, &c) == SYN_OK;
    c.kind = SYN_KIND_SYNERGETIC_BOUNDED;
    ok &= syn_init(&ctl, &c) == SYN_BAD_SYNERGETIC_INTEGRAL_ATTRACTOR
          && strcmp(syn_status_name(SYN_BAD_SYNERGETIC_INTEGRAL_ATTRACTOR),
                    "synergetic_integral.attractor") == 0;
    c.synergetic_integral.attractor = SYN_ATTRACTOR_RATIONAL;
    ok &= syn_init(&ctl, &c) == SYN_OK;
    c.synergetic_integral.anti_windup = 2;
    ok &= syn_init(&ctl, &c) == SYN_BAD_SYNERGETIC_INTEGRAL_ANTI_WINDUP;
    c.synergetic_integral.lambda_omega_rad_s = SYN_LITERAL(INFINITY);
    ok &= syn_init(&ctl, &c) == SYN_BAD_SYNERGETIC_INTEGRAL_LAMBDA_OMEGA_RAD_S;
    c.synergetic_integral.lambda_v_rad_s = SYN_LITERAL(0.0);
    ok &= syn_init(&ctl, &c) == SYN_BAD_SYNERGETIC_INTEGRAL_LAMBDA_V_RAD_S;
    c.synergetic_integral.T_omega_s = SYN_LITERAL(NAN);
    ok &= syn_init(&ctl, &c) == SYN_BAD_SYNERGETIC_INTEGRAL_T_OMEGA_S;
    c.synergetic_integral.T_v_s = SYN_LITERAL(-0.1);
    c.kind = SYN_KIND_SYNERGETIC_INTEGRAL;
    ok &= syn_init(&ctl, &c) == SYN_BAD_SYNERGETIC_INTEGRAL_T_V_S
          && strcmp(syn_status_name(SYN_BAD_SYNERGETIC_INTEGRAL_T_V_S),
                    "synergetic_integral.T_v_s") == 0;
    syn_config_default(&c); /* a kind's gains only for that kind; the 0.1.0 status names */
    c.kind = SYN_KIND_COMPUTED_TORQUE;
    c.smc.eta_v_m_s2 = SYN_LITERAL(0.0);
    ok &= syn_init(&ctl, &c) == SYN_OK;
    c.computed_torque.K_omega_rad_s = SYN_LITERAL(-1.0);
    ok &= syn_init(&ctl, &c) == SYN_BAD_CT_K_OMEGA
          && strcmp(syn_status_name(SYN_BAD_CT_K_OMEGA), "computed_torque.K_omega_rad_s") == 0;
    c.kind = SYN_KIND_SMC;
    ok &= syn_init(&ctl, &c) == SYN_BAD_SMC_ETA_V_M_S2 && SYN_BAD_SMC_ETA_V == SYN_BAD_SMC_ETA_V_M_S2;
    report(ok, "syn_init validates every field and names the first bad one", "");
}

static void test_non_finite(void)
{
    syn_config_t c;
    syn_controller_t ctl;
    syn_reference_t r = {SYN_LITERAL(1.0), SYN_LITERAL(2.0), SYN_LITERAL(0.5), SYN_LITERAL(1.0),
                         SYN_LITERAL(0.1), SYN_LITERAL(0.0), SYN_LITERAL(0.0)};
    syn_measurement_t s = {0.0, 0.0, 0.0, 0.0, 0.0};
    syn_output_t o;
    syn_memory_t before;
    int ok = 1;
    syn_config_default(&c);
    c.kind = SYN_KIND_PI; /* a law with memory: it must not change on a refused step */
    ok &= syn_init(&ctl, &c) == SYN_OK;
    ok &= syn_step(&ctl, &r, &s, &o) == SYN_OK;
    before = ctl.memory;
    s.v_m_s = SYN_LITERAL(NAN);
    ok &= syn_step(&ctl, &r, &s, &o) == SYN_BAD_INPUT;
    ok &= o.tau_right_Nm == 0 && o.tau_left_Nm == 0 && o.v_c_m_s == 0 && o.omega_c_rad_s == 0;
    ok &= memcmp(&before, &ctl.memory, sizeof before) == 0;
    s.v_m_s = SYN_LITERAL(0.0);
    r.dv_m_s2 = SYN_LITERAL(INFINITY);
    ok &= syn_step(&ctl, &r, &s, &o) == SYN_BAD_INPUT && o.tau_left_Nm == 0;
    r.dv_m_s2 = SYN_LITERAL(0.0);
    /* finite, but omega^2 overflows in the model */
    s.omega_rad_s = SYN_SINGLE ? SYN_LITERAL(1e30) : SYN_LITERAL(1e200);
    c.kind = SYN_KIND_SYNERGETIC;
    ok &= syn_init(&ctl, &c) == SYN_OK;
    ok &= syn_step(&ctl, &r, &s, &o) == SYN_BAD_OUTPUT;
    ok &= o.tau_right_Nm == 0 && o.tau_left_Nm == 0 && !isnan(o.lyapunov);
    ok &= syn_step(0, &r, &s, &o) == SYN_BAD_POINTER && o.tau_right_Nm == 0;
    s.omega_rad_s = SYN_LITERAL(0.0); /* the bounded kind's integrators: kept on a refusal */
    c.kind = SYN_KIND_SYNERGETIC_BOUNDED;
    c.model.max_wheel_torque_Nm = SYN_LITERAL(10.0);
    c.synergetic_integral.anti_windup = 0; /* 2 m off: anti-windup would hold z at 0 */
    ok &= syn_init(&ctl, &c) == SYN_OK;
    ok &= syn_step(&ctl, &r, &s, &o) == SYN_OK && ctl.memory.int_v_Nm != 0;
    before = ctl.memory;
    s.theta_rad = SYN_LITERAL(INFINITY);
    ok &= syn_step(&ctl, &r, &s, &o) == SYN_BAD_INPUT && o.tau_right_Nm == 0;
    ok &= memcmp(&before, &ctl.memory, sizeof before) == 0;
    report(ok, "a non-finite input or output: an error status and zero torques, memory kept",
           "");
}

static void test_reentrant_and_reset(void)
{
    syn_config_t c;
    syn_controller_t a, b, alone;
    syn_reference_t r;
    syn_measurement_t s = {0.0, 2.0, 0.0, 0.0, 0.0};
    syn_output_t oa, ob, o1;
    syn_real_t hold = SYN_LITERAL(0.0);
    int k, ok = 1;
    syn_config_default(&c);
    c.kind = SYN_KIND_PI;
    c.max_wheel_torque_Nm = SYN_LITERAL(10.0);
    c.model.max_wheel_torque_Nm = SYN_LITERAL(10.0);
    ok &= syn_init(&a, &c) == SYN_OK && syn_init(&alone, &c) == SYN_OK;
    c.kind = SYN_KIND_SMC;
    ok &= syn_init(&b, &c) == SYN_OK;
    for (k = 0; k < 50; k++) { /* two controllers interleaved: a is the same as alone */
        syn_reference_figure_eight(&r, SYN_LITERAL(10.0), SYN_LITERAL(0.2),
                                   (syn_real_t)k * SYN_LITERAL(0.005), &hold);
        ok &= syn_step(&a, &r, &s, &oa) == SYN_OK;
        ok &= syn_step(&b, &r, &s, &ob) == SYN_OK;
        ok &= syn_step(&alone, &r, &s, &o1) == SYN_OK;
        ok &= memcmp(&oa, &o1, sizeof oa) == 0;
    }
    ok &= oa.saturated != 0u && fabs((double)oa.tau_right_Nm) <= 10.0;
    ok &= a.memory.int_v_Nm != 0;
    syn_reset(&a);
    syn_reset(&alone);
    ok &= a.memory.int_v_Nm == 0 && a.memory.has_prev == 0;
    ok &= syn_step(&a, &r, &s, &oa) == SYN_OK && syn_step(&alone, &r, &s, &o1) == SYN_OK;
    ok &= memcmp(&oa, &o1, sizeof oa) == 0;
    report(ok, "reentrant (interleaved controllers), reset, torque limit and flags", "");
}

int main(int argc, char **argv)
{
    int i;
    vectors_t v;
    v.rows = malloc(sizeof(double[N_COLS]) * MAX_ROWS);
    if (!v.rows) {
        return 2;
    }
    if (argc > 2 && strcmp(argv[1], "--csv") == 0) {
        csv = fopen(argv[2], "w");
        if (!csv) {
            fprintf(stderr, "cannot write %s\n", argv[2]);
            return 2;
        }
        fprintf(csv, "file,precision,rows,values,identical,max_error,max_ulp,passed\n");
        argv += 2;
        argc -= 2;
    }
    printf("syntrack C library %s, %s build\n", SYN_VERSION, SYN_SINGLE ? "float" : "double");
    test_validation();
    test_non_finite();
    test_reentrant_and_reset();
    for (i = 1; i < argc; i++) {
        char err[512] = "", detail[512] = "";
        const char *name = strrchr(argv[i], '/') ? strrchr(argv[i], '/') + 1 : argv[i];
        if (!read_vectors(argv[i], &v, err, sizeof err)) {
            report(0, name, err);
            continue;
        }
        report(v.n_rows > 0 && replay(&v, name, detail, sizeof detail), name,
               v.n_rows > 0 ? detail : "no rows");
        check_generator(&v, name);
    }
    free(v.rows);
    if (csv) {
        fclose(csv);
    }
    printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
