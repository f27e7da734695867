/* The controller's life: syn_init (every field validated, the first bad one named), syn_reset,
 * syn_is_initialised; the defaults, the model terms. syn_controller.c steps it. */
#include "syntrack.h"
#include "syn_math.h"

/* constraints.POSITIVE within a plausible range [low, high] (0 and INFINITY where the
 * simulator declares none): finite, > 0 and in range */
static int within(syn_real_t x, syn_real_t low, syn_real_t high)
{
    return isfinite(x) && x > SYN_K(0.0) && x >= low && x <= high;
}

/* constraints.POSITIVE_OR_INF within a plausible range: +inf (no limit), or within */
static int within_or_inf(syn_real_t x, syn_real_t low, syn_real_t high)
{
    return x == SYN_K(INFINITY) || within(x, low, high);
}

/* constraints.NON_NEGATIVE within a plausible range (the wheel friction): 0 (none), or within */
static int within_or_zero(syn_real_t x, syn_real_t low, syn_real_t high)
{
    return x == SYN_K(0.0) || within(x, low, high);
}

static int positive(syn_real_t x, syn_real_t low, syn_real_t high) /* a gain's test */
{
    return within(x, low, high);
}

static int flag(int x, int low, int high) /* 0 or 1 */
{
    return x >= low && x <= high;
}

static int choice(int x, int low, int high) /* an enum's code */
{
    return x >= low && x <= high;
}

static syn_status_t check_model(const syn_model_t *p)
{
    if (!SYN_VALID_MODEL_CHASSIS_MASS_KG(p->chassis_mass_kg)) {
        return SYN_BAD_MODEL_CHASSIS_MASS;
    }
    if (!SYN_VALID_MODEL_COM_OFFSET_M(p->com_offset_m)) {
        return SYN_BAD_MODEL_COM_OFFSET;
    }
    if (!SYN_VALID_MODEL_WHEEL_RADIUS_M(p->wheel_radius_m)) {
        return SYN_BAD_MODEL_WHEEL_RADIUS;
    }
    if (!SYN_VALID_MODEL_HALF_TRACK_M(p->half_track_m)) {
        return SYN_BAD_MODEL_HALF_TRACK;
    }
    if (!SYN_VALID_MODEL_LINEAR_INERTIA_KG(p->linear_inertia_kg)) {
        return SYN_BAD_MODEL_LINEAR_INERTIA;
    }
    if (!SYN_VALID_MODEL_ANGULAR_INERTIA_KGM2(p->angular_inertia_kgm2)) {
        return SYN_BAD_MODEL_ANGULAR_INERTIA;
    }
    if (!SYN_VALID_MODEL_MAX_WHEEL_TORQUE_NM(p->max_wheel_torque_Nm)) {
        return SYN_BAD_MODEL_MAX_WHEEL_TORQUE;
    }
    if (!SYN_VALID_MODEL_VISCOUS_NM_S_RAD(p->viscous_Nm_s_rad)) {
        return SYN_BAD_MODEL_VISCOUS;
    }
    if (!SYN_VALID_MODEL_COULOMB_NM(p->coulomb_Nm)) {
        return SYN_BAD_MODEL_COULOMB;
    }
    return SYN_OK;
}

/* shaping.Shaping's checks: every field, enabled or not (as its __post_init__) */
static syn_status_t check_shaping(const syn_shaping_t *sh, syn_real_t dt_s)
{
    if (!(sh->enabled == 0 || sh->enabled == 1)) {
        return SYN_BAD_SHAPING_ENABLED;
    }
    if (!SYN_VALID_SHAPING_MAX_SPEED_M_S(sh->max_speed_m_s)) {
        return SYN_BAD_SHAPING_MAX_SPEED;
    }
    if (!SYN_VALID_SHAPING_MAX_TURN_RATE_RAD_S(sh->max_turn_rate_rad_s)) {
        return SYN_BAD_SHAPING_MAX_TURN_RATE;
    }
    if (!SYN_VALID_SHAPING_MAX_ACCEL_M_S2(sh->max_accel_m_s2)) {
        return SYN_BAD_SHAPING_MAX_ACCEL;
    }
    if (!SYN_VALID_SHAPING_MAX_ANGULAR_ACCEL_RAD_S2(sh->max_angular_accel_rad_s2)) {
        return SYN_BAD_SHAPING_MAX_ANGULAR_ACCEL;
    }
    /* shaping.check_step, only when enabled: the follower is unstable from bandwidth dt = 2 */
    if (!SYN_VALID_SHAPING_BANDWIDTH_RAD_S(sh->bandwidth_rad_s)
        || (sh->enabled && !(sh->bandwidth_rad_s * dt_s < 2))) {
        return SYN_BAD_SHAPING_BANDWIDTH;
    }
    if (!SYN_VALID_SHAPING_MAX_LATERAL_ACCEL_M_S2(sh->max_lateral_accel_m_s2)) {
        return SYN_BAD_SHAPING_MAX_LATERAL_ACCEL;
    }
    return SYN_OK;
}

/* The gains of the config's kind in order, then its combination rules (syntrack_kinds.h). */
static syn_status_t check_inner_loop(const syn_config_t *c)
{
    unsigned int kind = SYN_KIND_BIT(c->kind); /* check_config admits only known kinds */
#define SYN_CHECK_GAIN_(kinds_, test_, group_, member_, status_, low_, high_) \
    if ((kind & (kinds_) & (unsigned)(SYN_KINDS_ENABLED)) \
        && !test_(c->group_.member_, low_, high_)) { \
        return status_; \
    }
    SYN_GAIN_CHECKS(SYN_CHECK_GAIN_)
#undef SYN_CHECK_GAIN_
#define SYN_CHECK_FINITE_DIFFERENCE_(kind_, group_, member_, status_) \
    if (SYN_KIND_ENABLED(kind_) && c->kind == (kind_) \
        && c->derivative == SYN_DERIVATIVE_FINITE_DIFFERENCE \
        && !c->group_.member_) { \
        return status_; \
    }
    SYN_FINITE_DIFFERENCE_NEEDS(SYN_CHECK_FINITE_DIFFERENCE_)
#undef SYN_CHECK_FINITE_DIFFERENCE_
    return SYN_OK;
}

int syn_known_kind_(syn_kind_t kind)
{
    unsigned int code = (unsigned int)kind; /* a negative kind wraps to a large code */
    return code < 32u && (SYN_KIND_BIT(code) & (unsigned)(SYN_KINDS_ENABLED)) != 0;
}

static syn_status_t check_config(const syn_config_t *c)
{
    syn_status_t status;
    if (!syn_known_kind_(c->kind)) {
        return SYN_BAD_KIND;
    }
    if (!SYN_VALID_DT_S(c->dt_s)) {
        return SYN_BAD_DT_S;
    }
    if (!SYN_VALID_K_X(c->k_x)) {
        return SYN_BAD_K_X;
    }
    if (!SYN_VALID_K_Y(c->k_y)) {
        return SYN_BAD_K_Y;
    }
    if (!SYN_VALID_K_THETA(c->k_theta)) {
        return SYN_BAD_K_THETA;
    }
    if (!(c->derivative == SYN_DERIVATIVE_ANALYTIC
          || c->derivative == SYN_DERIVATIVE_FINITE_DIFFERENCE)) {
        return SYN_BAD_DERIVATIVE;
    }
    status = check_inner_loop(c);
    if (status != SYN_OK) {
        return status;
    }
    if (c->kind != SYN_KIND_KINEMATIC) {
        status = check_model(&c->model);
        if (status != SYN_OK) {
            return status;
        }
    }
    status = check_shaping(&c->shaping, c->dt_s);
    if (status != SYN_OK) {
        return status;
    }
    if (c->shaping.enabled && c->kind != SYN_KIND_KINEMATIC
        && c->derivative == SYN_DERIVATIVE_FINITE_DIFFERENCE) {
        return SYN_BAD_SHAPING_WITH_FINITE_DIFFERENCE;
    }
    if (!SYN_VALID_MAX_WHEEL_TORQUE_NM(c->max_wheel_torque_Nm)) {
        return SYN_BAD_MAX_WHEEL_TORQUE;
    }
    return SYN_OK;
}

syn_status_t syn_init(syn_controller_t *controller, const syn_config_t *config)
{
    syn_status_t status;
    if (controller == 0) {
        return SYN_BAD_POINTER;
    }
    controller->initialised = 0u; /* until this init succeeds */
    if (config == 0) {
        return SYN_BAD_POINTER;
    }
    status = check_config(config);
    if (status != SYN_OK) {
        return status;
    }
    controller->config = *config;
    syn_reset(controller);
    controller->initialised = SYN_INITIALISED;
    return SYN_OK;
}

int syn_is_initialised(const syn_controller_t *controller)
{
    return controller != 0 && controller->initialised == SYN_INITIALISED;
}

void syn_reset(syn_controller_t *controller)
{
    syn_memory_t zero = {0};
    if (controller != 0) {
        controller->memory = zero;
    }
}

const char *syn_status_name(syn_status_t status)
{
#define SYN_STATUS_NAME_(status_, name_) name_,
    static const char *const names[SYN_N_STATUS] = {SYN_STATUSES(SYN_STATUS_NAME_)};
#undef SYN_STATUS_NAME_
    unsigned int index = (unsigned int)status; /* enums may be short and unsigned (ARM EABI) */
    if (index >= (unsigned int)SYN_N_STATUS) {
        return "an unknown status";
    }
    return names[index];
}

syn_status_t syn_model_from_robot(syn_model_t *model, syn_real_t mass_kg,
                                  syn_real_t wheel_mass_kg, syn_real_t chassis_inertia_kgm2,
                                  syn_real_t wheel_inertia_kgm2,
                                  syn_real_t wheel_diameter_inertia_kgm2,
                                  syn_real_t com_offset_m, syn_real_t wheel_radius_m,
                                  syn_real_t half_track_m, syn_real_t max_wheel_torque_Nm)
{
    syn_real_t m_c = mass_kg - SYN_K(2.0) * wheel_mass_kg;
    syn_real_t r2 = wheel_radius_m * wheel_radius_m;
    syn_real_t l2 = half_track_m * half_track_m;
    syn_real_t inertia = chassis_inertia_kgm2 + m_c * com_offset_m * com_offset_m
                         + SYN_K(2.0) * wheel_mass_kg * l2
                         + SYN_K(2.0) * wheel_diameter_inertia_kgm2;
    if (model == 0) {
        return SYN_BAD_POINTER;
    }
    model->chassis_mass_kg = m_c;
    model->com_offset_m = com_offset_m;
    model->wheel_radius_m = wheel_radius_m;
    model->half_track_m = half_track_m;
    model->linear_inertia_kg = mass_kg + SYN_K(2.0) * wheel_inertia_kgm2 / r2;
    model->angular_inertia_kgm2 = inertia + SYN_K(2.0) * l2 * wheel_inertia_kgm2 / r2;
    model->max_wheel_torque_Nm = max_wheel_torque_Nm;
    model->viscous_Nm_s_rad = SYN_K(0.0); /* no friction: the caller sets it */
    model->coulomb_Nm = SYN_K(0.0);
    /* RobotParams' checks: each parameter by its rule, then a chassis mass left */
#define SYN_CHECK_ROBOT_(parameter_, status_, test_, low_, high_) \
    if (!test_(parameter_, low_, high_)) { \
        return status_; \
    }
    SYN_ROBOT_CHECKS(SYN_CHECK_ROBOT_)
#undef SYN_CHECK_ROBOT_
    if (!(m_c > SYN_K(0.0))) { /* two wheels weigh the whole robot: robot.py names m_w */
        return SYN_BAD_ROBOT_WHEEL_MASS_KG;
    }
    return check_model(model);
}

void syn_config_default(syn_config_t *config)
{
    syn_config_t c = {0};
    if (config == 0) {
        return;
    }
    c.kind = SYN_KIND_SYNERGETIC;
    c.dt_s = SYN_K(0.005);
    c.k_x = SYN_K(2.8);
    c.k_y = SYN_K(0.1);
    c.k_theta = SYN_K(0.1);
    c.derivative = SYN_DERIVATIVE_ANALYTIC;
    /* every inner loop's gains at its kind's defaults (the registry's; PI's from the default
       model, docs/baselines.md's tuning rule) */
#define SYN_SET_DEFAULT_(group_, member_, value_) c.group_.member_ = value_;
    SYN_GAIN_DEFAULTS(SYN_SET_DEFAULT_)
#undef SYN_SET_DEFAULT_
    (void)syn_model_from_robot(&c.model, SYN_K(27.0), SYN_K(0.5), SYN_K(0.732), SYN_K(0.0025),
                               SYN_K(0.0012), SYN_K(0.05), SYN_K(0.0975), SYN_K(0.164),
                               SYN_K(INFINITY));
    c.shaping.enabled = 0;
    c.shaping.max_speed_m_s = SYN_K(INFINITY);
    c.shaping.max_turn_rate_rad_s = SYN_K(INFINITY);
    c.shaping.max_accel_m_s2 = SYN_K(INFINITY);
    c.shaping.max_angular_accel_rad_s2 = SYN_K(INFINITY);
    c.shaping.bandwidth_rad_s = SYN_K(100.0);
    c.shaping.max_lateral_accel_m_s2 = SYN_K(INFINITY);
    c.max_wheel_torque_Nm = SYN_K(INFINITY);
    *config = c;
}
