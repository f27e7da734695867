/*
 * Misuse of the API, table-driven: every config field of every kind set to NaN, +-inf, zero,
 * negative and (where the simulator declares a plausible range) absurd values; syn_step on a
 * never-initialised, a failed-init and a corrupted controller; NULL for every pointer; a
 * non-finite value in every input; syn_model_from_robot's physical parameters. Each refusal
 * must name the field (syn_status_name: the field path, as the simulator's messages do) and
 * leave zero torques. `make -C c test` runs it in every build and under ASan and UBSan. */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "check.h"
#include "syntrack.h"

#define N_OF(a) (sizeof(a) / sizeof((a)[0]))
#define SET_REAL(base, offset, value) (*(syn_real_t *)(void *)((char *)(base) + (offset)) = (value))
#define SET_INT(base, offset, value) (*(int *)(void *)((char *)(base) + (offset)) = (value))

static syn_reference_t reference(void)
{
    syn_reference_t r = {SYN_LITERAL(1.0), SYN_LITERAL(2.0), SYN_LITERAL(0.5), SYN_LITERAL(1.0),
                         SYN_LITERAL(0.1), SYN_LITERAL(0.0), SYN_LITERAL(0.0)};
    return r;
}

static syn_measurement_t measurement(void)
{
    syn_measurement_t s = {SYN_LITERAL(0.0), SYN_LITERAL(0.0), SYN_LITERAL(0.0), SYN_LITERAL(0.2),
                           SYN_LITERAL(0.0)};
    return s;
}

static int zero_output(const syn_output_t *o)
{
    return o->tau_right_Nm == 0 && o->tau_left_Nm == 0 && o->tau_right_cmd_Nm == 0
           && o->tau_left_cmd_Nm == 0 && o->v_c_m_s == 0 && o->omega_c_rad_s == 0
           && o->e_x_m == 0 && o->e_y_m == 0 && o->e_theta_rad == 0 && o->lyapunov == 0
           && o->saturated == 0u;
}

/* syn_step on a controller that must refuse: the status, and zero torques */
static int step_refuses(syn_controller_t *ctl, syn_status_t expected)
{
    syn_reference_t r = reference();
    syn_measurement_t s = measurement();
    syn_output_t o;
    memset(&o, 0x5A, sizeof o);
    return syn_step(ctl, &r, &s, &o) == expected && zero_output(&o);
}

static const double paper_robot[9] = {27.0, 0.5, 0.732, 0.0025, 0.0012, 0.05, 0.0975, 0.164,
                                      10.0};

/* syn_model_from_robot of nine parameters */
static syn_status_t model_of(syn_model_t *m, const double p[9])
{
    return syn_model_from_robot(m, (syn_real_t)p[0], (syn_real_t)p[1], (syn_real_t)p[2],
                                (syn_real_t)p[3], (syn_real_t)p[4], (syn_real_t)p[5],
                                (syn_real_t)p[6], (syn_real_t)p[7], (syn_real_t)p[8]);
}

/* ---- the config: every field, every bad value ---- */

#define INF_OK 1u  /* +inf is valid (no limit) */
#define LOW 2u     /* a plausible lower bound above 0 is declared: 1e-30 is refused */
#define HIGH 4u    /* a plausible upper bound is declared: 1e30 is refused */
#define MODEL 8u   /* a torque law's: the kinematic kind does not read it */
#define ZERO_OK 16u /* 0 is valid (no wheel friction) */

typedef struct {
    const char *name; /* the field path, what syn_status_name gives for its refusal */
    size_t offset;
    unsigned int rule;
} real_field_t;

#define FIELD(member, rule) {#member, offsetof(syn_config_t, member), rule}
static const real_field_t real_fields[] = {
    FIELD(dt_s, LOW | HIGH), /* run_options.DT_S */
    FIELD(k_x, 0u), FIELD(k_y, 0u), FIELD(k_theta, 0u), /* the registry declares no range */
    /* the model terms: the image of robot.py's plausible ranges (derived terms: no floor) */
    FIELD(model.chassis_mass_kg, MODEL | HIGH),
    FIELD(model.com_offset_m, MODEL | LOW | HIGH),
    FIELD(model.wheel_radius_m, MODEL | LOW | HIGH),
    FIELD(model.half_track_m, MODEL | LOW | HIGH),
    FIELD(model.linear_inertia_kg, MODEL | LOW | HIGH),
    FIELD(model.angular_inertia_kgm2, MODEL | HIGH),
    FIELD(model.max_wheel_torque_Nm, MODEL | INF_OK | LOW | HIGH),
    FIELD(model.viscous_Nm_s_rad, MODEL | ZERO_OK | HIGH),
    FIELD(model.coulomb_Nm, MODEL | ZERO_OK | HIGH),
    FIELD(shaping.max_speed_m_s, INF_OK), FIELD(shaping.max_turn_rate_rad_s, INF_OK),
    FIELD(shaping.max_accel_m_s2, INF_OK), FIELD(shaping.max_angular_accel_rad_s2, INF_OK),
    FIELD(shaping.bandwidth_rad_s, LOW | HIGH),
    FIELD(shaping.max_lateral_accel_m_s2, INF_OK | LOW | HIGH),
    FIELD(max_wheel_torque_Nm, INF_OK | LOW | HIGH), /* the plant robot's limit */
};

static const syn_kind_t all_kinds[] = {
#define KIND_(kind_, name_) kind_,
    SYN_KINDS(KIND_)
#undef KIND_
};

/* the kinds compiled in (SYN_KINDS_ENABLED), set by main */
static syn_kind_t kinds[N_OF(all_kinds)];
static size_t n_kinds;

/* a kind compiled in, the first of those asked for */
static syn_kind_t enabled(syn_kind_t wanted, syn_kind_t other)
{
    return SYN_KIND_ENABLED(wanted) ? wanted : other;
}

static syn_config_t config_of(syn_kind_t kind)
{
    syn_config_t c;
    syn_config_default(&c);
    c.kind = kind;
    return c;
}

/* init must refuse c naming `name`, and leave ctl uninitialised even if it was before */
static int refuses(const syn_config_t *c, const char *name)
{
    syn_controller_t ctl;
    syn_config_t good = config_of(kinds[0]);
    syn_status_t status;
    int ok = syn_init(&ctl, &good) == SYN_OK && syn_is_initialised(&ctl);
    status = syn_init(&ctl, c);
    ok &= status != SYN_OK && strcmp(syn_status_name(status), name) == 0;
    ok &= !syn_is_initialised(&ctl) && step_refuses(&ctl, SYN_NOT_INITIALISED);
    return ok;
}

static int accepts(const syn_config_t *c)
{
    syn_controller_t ctl;
    syn_reference_t r = reference();
    syn_measurement_t s = measurement();
    syn_output_t o;
    return syn_init(&ctl, c) == SYN_OK && syn_is_initialised(&ctl)
           && syn_step(&ctl, &r, &s, &o) == SYN_OK;
}

static void test_real_fields(void)
{
    static const double always_bad[] = {NAN, -INFINITY, 0.0, -0.0, -1.0, -1e30};
    size_t k, f, v;
    for (k = 0; k < n_kinds; k++) {
        for (f = 0; f < N_OF(real_fields); f++) {
            const real_field_t *field = &real_fields[f];
            syn_config_t c = config_of(kinds[k]);
            int checked = !(field->rule & MODEL) || kinds[k] != SYN_KIND_KINEMATIC;
            for (v = 0; v < N_OF(always_bad); v++) {
                int zero = (field->rule & ZERO_OK) && always_bad[v] == 0.0; /* and -0.0 */
                SET_REAL(&c, field->offset, (syn_real_t)always_bad[v]);
                check(checked && !zero ? refuses(&c, field->name) : accepts(&c),
                      "kind %d, %s = %g: %s", (int)kinds[k], field->name, always_bad[v],
                      checked && !zero ? "refused, naming it" : "valid or not read: accepted");
            }
            c = config_of(kinds[k]);
            SET_REAL(&c, field->offset, SYN_LITERAL(INFINITY));
            check((field->rule & INF_OK) || !checked ? accepts(&c) : refuses(&c, field->name),
                  "kind %d, %s = inf", (int)kinds[k], field->name);
            c = config_of(kinds[k]);
            SET_REAL(&c, field->offset, SYN_LITERAL(1e30));
            check((field->rule & HIGH) && checked ? refuses(&c, field->name) : 1,
                  "kind %d, %s = 1e30: outside the plausible range", (int)kinds[k],
                  field->name);
            c = config_of(kinds[k]);
            SET_REAL(&c, field->offset, SYN_LITERAL(1e-30));
            check((field->rule & LOW) && checked ? refuses(&c, field->name) : 1,
                  "kind %d, %s = 1e-30: outside the plausible range", (int)kinds[k],
                  field->name);
        }
    }
}

/* Each gain: refused for the kinds that have it, not read by the others (as in the simulator,
 * where a kind has only its own gains); the list is the generated one, syn_init's. */
static void test_gains(void)
{
    static const double bad_real[] = {NAN, INFINITY, -INFINITY, 0.0, -1.0};
    static const int bad_int[] = {2, -1, 1000};
    size_t k, v;
#define GAIN_(kinds_, test_, group_, member_, ...) \
    for (k = 0; k < n_kinds; k++) { \
        syn_kind_t kind = kinds[k]; \
        syn_config_t c = config_of(kind); \
        int has = (SYN_KIND_BIT(kind) & (kinds_)) != 0; \
        int is_int = strcmp(#test_, "positive") != 0; /* flag, choice */ \
        for (v = 0; v < (is_int ? N_OF(bad_int) : N_OF(bad_real)); v++) { \
            c = config_of(kind); \
            if (is_int) { \
                SET_INT(&c, offsetof(syn_config_t, group_.member_), bad_int[v]); \
            } else { \
                SET_REAL(&c, offsetof(syn_config_t, group_.member_), (syn_real_t)bad_real[v]); \
            } \
            check(has ? refuses(&c, #group_ "." #member_) : accepts(&c), \
                  "kind %d, %s.%s bad value %d: %s", (int)kind, #group_, #member_, (int)v, \
                  has ? "refused, naming it" : "another kind's gain: accepted"); \
        } \
    }
    SYN_GAIN_CHECKS(GAIN_)
#undef GAIN_
}

/* A kind left out at compile time (-DSYN_KINDS_ENABLED) is refused, naming "kind". */
static void test_kinds_compiled_out(void)
{
    size_t k;
    for (k = 0; k < N_OF(all_kinds); k++) {
        syn_config_t c = config_of(all_kinds[k]);
        check(SYN_KIND_ENABLED(all_kinds[k]) ? accepts(&c) : refuses(&c, "kind"),
              "kind %d (%s): %s", (int)all_kinds[k],
              SYN_KIND_ENABLED(all_kinds[k]) ? "compiled in" : "compiled out",
              SYN_KIND_ENABLED(all_kinds[k]) ? "accepted" : "refused");
    }
}

static void test_int_fields_and_combinations(void)
{
    static const int bad_kind[] = {-1, 7, 31, 32, 33, 1000};
    syn_config_t c;
    size_t i;
    for (i = 0; i < N_OF(bad_kind); i++) {
        c = config_of(kinds[0]);
        SET_INT(&c, offsetof(syn_config_t, kind), bad_kind[i]);
        check(refuses(&c, "kind"), "kind = %d refused", bad_kind[i]);
        c = config_of(kinds[0]);
        SET_INT(&c, offsetof(syn_config_t, derivative), bad_kind[i] == 7 ? 2 : bad_kind[i]);
        check(refuses(&c, "derivative"), "derivative = %d refused", bad_kind[i]);
        c = config_of(kinds[0]);
        c.shaping.enabled = bad_kind[i] == 7 ? 2 : bad_kind[i];
        check(refuses(&c, "shaping.enabled"), "shaping.enabled = %d refused", c.shaping.enabled);
    }
    c = config_of(kinds[0]); /* shaping.check_step: only when shaping is enabled */
    c.shaping.bandwidth_rad_s = SYN_LITERAL(400.0);
    check(accepts(&c), "bandwidth * dt = 2 with shaping disabled: accepted (Python's check_step)");
    c.shaping.enabled = 1;
    check(refuses(&c, "shaping.bandwidth_rad_s"), "bandwidth * dt = 2, shaping enabled");
    if (SYN_KIND_ENABLED(SYN_KIND_SYNERGETIC_INTEGRAL)) {
        c = config_of(SYN_KIND_SYNERGETIC_INTEGRAL);
        c.synergetic_integral.T_v_s = SYN_LITERAL(0.0);
        check(refuses(&c, "synergetic_integral.T_v_s"), "the integral kind's T_v_s = 0");
        c.synergetic_integral.T_v_s = SYN_LITERAL(NAN);
        check(refuses(&c, "synergetic_integral.T_v_s"), "the integral kind's T_v_s = NaN");
    }
}

/* ---- the controller's state: never initialised, failed init, corrupted after init ---- */
static void test_init_guard(void)
{
    static const unsigned char fills[] = {0x00, 0xA5, 0xFF, 0x01};
    syn_controller_t ctl;
    syn_config_t c = config_of(kinds[0]);
    size_t i;
    for (i = 0; i < N_OF(fills); i++) {
        memset(&ctl, fills[i], sizeof ctl);
        check(!syn_is_initialised(&ctl) && step_refuses(&ctl, SYN_NOT_INITIALISED),
              "never initialised (filled with 0x%02X): SYN_NOT_INITIALISED, zero torques",
              fills[i]);
        c.dt_s = SYN_LITERAL(NAN);
        check(syn_init(&ctl, &c) == SYN_BAD_DT_S && !syn_is_initialised(&ctl)
              && step_refuses(&ctl, SYN_NOT_INITIALISED),
              "failed init (dt_s = NaN) on a 0x%02X fill: syn_step refuses", fills[i]);
        c.dt_s = SYN_LITERAL(0.005);
        check(syn_init(&ctl, &c) == SYN_OK && syn_is_initialised(&ctl), "init succeeds");
        syn_reset(&ctl);
        check(syn_is_initialised(&ctl) && !step_refuses(&ctl, SYN_NOT_INITIALISED),
              "syn_reset keeps it initialised");
    }
    check(strcmp(syn_status_name(SYN_NOT_INITIALISED), "ok") != 0
          && SYN_NOT_INITIALISED > SYN_BAD_OUTPUT, "SYN_NOT_INITIALISED is new, after the others");
    check(SYN_OK == 0 && SYN_BAD_POINTER == 1 && SYN_BAD_KIND == 2 && SYN_BAD_DT_S == 3,
          "the first statuses keep their values");
    ctl.config.kind = (syn_kind_t)7; /* a kind changed after init */
    check(step_refuses(&ctl, SYN_BAD_KIND), "a kind corrupted after init: SYN_BAD_KIND");
    check(syn_init(&ctl, &c) == SYN_OK, "init again");
    ctl.config.kind = (syn_kind_t)-1;
    check(step_refuses(&ctl, SYN_BAD_KIND), "kind -1 after init: SYN_BAD_KIND");
}

/* ---- NULL pointers ---- */
static void test_null_pointers(void)
{
    syn_controller_t ctl;
    syn_config_t c = config_of(kinds[0]);
    syn_reference_t r = reference();
    syn_measurement_t s = measurement();
    syn_output_t o;
    syn_model_t m;
    syn_real_t hold = SYN_LITERAL(0.0), d[3] = {SYN_LITERAL(1.0), SYN_LITERAL(0.0),
                                                 SYN_LITERAL(0.0)};
    check(syn_init(0, &c) == SYN_BAD_POINTER, "syn_init(NULL, config)");
    check(syn_init(&ctl, &c) == SYN_OK && syn_init(&ctl, 0) == SYN_BAD_POINTER
          && !syn_is_initialised(&ctl), "syn_init(controller, NULL): refused, uninitialised");
    check(syn_init(&ctl, &c) == SYN_OK, "init");
    check(syn_step(0, &r, &s, &o) == SYN_BAD_POINTER && zero_output(&o), "syn_step(NULL, ...)");
    check(syn_step(&ctl, 0, &s, &o) == SYN_BAD_POINTER && zero_output(&o), "NULL reference");
    check(syn_step(&ctl, &r, 0, &o) == SYN_BAD_POINTER && zero_output(&o), "NULL measurement");
    check(syn_step(&ctl, &r, &s, 0) == SYN_BAD_POINTER, "NULL output");
    syn_reset(0);
    syn_config_default(0);
    check(!syn_is_initialised(0), "syn_is_initialised(NULL) is 0");
    check(model_of(0, paper_robot) == SYN_BAD_POINTER, "syn_model_from_robot(NULL, ...)");
    check(model_of(&m, paper_robot) == SYN_OK, "syn_model_from_robot");
    check(syn_reference_square(&r, 10, SYN_LITERAL(0.2), 1.0, 0) == SYN_BAD_POINTER,
          "syn_reference_square with a NULL theta_hold");
    check(syn_reference_square(0, 10, SYN_LITERAL(0.2), 1.0, &hold) == SYN_BAD_POINTER,
          "syn_reference_square with a NULL reference");
    check(syn_reference_figure_eight(&r, 10, SYN_LITERAL(0.2), 1.0, 0) == SYN_BAD_POINTER,
          "syn_reference_figure_eight with a NULL theta_hold");
    check(syn_reference_figure_eight(0, 10, SYN_LITERAL(0.2), 1.0, &hold) == SYN_BAD_POINTER,
          "syn_reference_figure_eight with a NULL reference");
    check(syn_reference_from_derivatives(&r, 0, 0, d, d, 0) == SYN_BAD_POINTER
          && syn_reference_from_derivatives(&r, 0, 0, 0, d, &hold) == SYN_BAD_POINTER
          && syn_reference_from_derivatives(&r, 0, 0, d, 0, &hold) == SYN_BAD_POINTER
          && syn_reference_from_derivatives(0, 0, 0, d, d, &hold) == SYN_BAD_POINTER,
          "syn_reference_from_derivatives with a NULL pointer");
    check(syn_reference_figure_eight(&r, 10, SYN_LITERAL(0.2), 1.0, &hold) == SYN_OK,
          "syn_reference_figure_eight");
    check(strcmp(syn_status_name((syn_status_t)-1), "an unknown status") == 0
          && strcmp(syn_status_name(SYN_N_STATUS), "an unknown status") == 0,
          "syn_status_name of an unknown status");
    check(strcmp(syn_status_name(SYN_TABLE_PAST_END), "k: past the end of the reference table")
          == 0 && (int)SYN_TABLE_PAST_END == (int)SYN_N_STATUS - 1,
          "SYN_TABLE_PAST_END: the last status, named");
}

/* ---- every input non-finite: SYN_BAD_INPUT, zero torques, memory kept ---- */
static void test_inputs(void)
{
    static const double bad[] = {NAN, INFINITY, -INFINITY};
    syn_controller_t ctl;
    syn_config_t c = config_of(enabled(SYN_KIND_PI, kinds[0])); /* PI: a law with memory */
    size_t i, v;
    for (i = 0; i < 12; i++) {
        for (v = 0; v < N_OF(bad); v++) {
            syn_reference_t r = reference();
            syn_measurement_t s = measurement();
            syn_output_t o;
            syn_memory_t before;
            int ok = syn_init(&ctl, &c) == SYN_OK && syn_step(&ctl, &r, &s, &o) == SYN_OK;
            before = ctl.memory;
            if (i < 7) {
                ((syn_real_t *)(void *)&r)[i] = (syn_real_t)bad[v];
            } else {
                ((syn_real_t *)(void *)&s)[i - 7] = (syn_real_t)bad[v];
            }
            ok &= syn_step(&ctl, &r, &s, &o) == SYN_BAD_INPUT && zero_output(&o);
            ok &= memcmp(&before, &ctl.memory, sizeof before) == 0;
            check(ok, "input %d = %g: SYN_BAD_INPUT, zero torques, memory kept", (int)i, bad[v]);
        }
    }
}

/* ---- syn_model_from_robot names the physical parameter ---- */
static void test_model_from_robot(void)
{
    static const char *names[9] = {
        "robot.mass_kg", "robot.wheel_mass_kg", "robot.chassis_inertia_kgm2",
        "robot.wheel_inertia_kgm2", "robot.wheel_diameter_inertia_kgm2", "robot.com_offset_m",
        "robot.wheel_radius_m", "robot.half_track_m", "robot.max_wheel_torque_Nm"};
    static const double bad[] = {NAN, INFINITY, -INFINITY, 0.0, -1.0, 1e30, 1e-30};
    static const double light[9] = {1.0, 0.5, 0.732, 0.0025, 0.0012, 0.05, 0.0975, 0.164, 10.0};
    syn_model_t m;
    size_t i, v;
    for (i = 0; i < 9; i++) {
        for (v = 0; v < N_OF(bad); v++) {
            double p[9];
            syn_status_t status;
            memcpy(p, paper_robot, sizeof p);
            p[i] = bad[v];
            status = model_of(&m, p);
            if (i == 8 && bad[v] == INFINITY) { /* no torque limit */
                check(status == SYN_OK, "robot.max_wheel_torque_Nm = inf accepted");
                continue;
            }
            check(status != SYN_OK && strcmp(syn_status_name(status), names[i]) == 0,
                  "syn_model_from_robot, %s = %g: names it (got %s)", names[i], bad[v],
                  syn_status_name(status));
        }
    }
    check(strcmp(syn_status_name(model_of(&m, light)), "robot.wheel_mass_kg") == 0,
          "two wheels weighing the whole robot: robot.wheel_mass_kg (as the simulator says)");
    memset(&m, 0x5A, sizeof m);
    check(model_of(&m, paper_robot) == SYN_OK && m.viscous_Nm_s_rad == SYN_LITERAL(0.0)
              && m.coulomb_Nm == SYN_LITERAL(0.0),
          "syn_model_from_robot: no wheel friction (0, set afterwards)");
}

int main(void)
{
    size_t k;
    for (k = 0; k < N_OF(all_kinds); k++) {
        if (SYN_KIND_ENABLED(all_kinds[k])) {
            kinds[n_kinds++] = all_kinds[k];
        }
    }
    printf("syntrack C library %s, %s build: misuse\n", SYN_VERSION,
           SYN_SINGLE ? "float" : "double");
    test_real_fields();
    test_gains();
    test_kinds_compiled_out();
    test_int_fields_and_combinations();
    test_init_guard();
    test_null_pointers();
    test_inputs();
    test_model_from_robot();
    return done("misuse (config fields, init guard, NULL pointers, inputs, robot parameters)");
}
