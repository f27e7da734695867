/*
 * syntrack: the cascade trajectory-tracking controller of a differential-drive robot, in C99.
 *
 * The controller side of one control period, exactly as the simulator (syntrack, numba
 * kernels) computes it: pose error (eq. 12), the Lyapunov kinematic law (eq. 19) and V
 * (eq. 17), the analytic v_c', omega_c' (erratum 6) or a backward difference, the optional
 * command shaping with its exact rate, one of the cascade inner loops (synergetic eq. 25
 * corrected, PI with anti-windup, backstepping computed torque, sliding mode, the synergetic
 * loop with integral macro-variables and its bounded-attractor variant) through the
 * inverse dynamics of eq. (9) with the model's wheel friction compensated, the torque split
 * and the per-wheel torque limit.
 *
 * No dynamic memory, no global state, no I/O; depends on <math.h> only; reentrant (every
 * function works on the structures it is given). SI units throughout, in the names.
 *
 * Precision: SYN_REAL selects the type, double (default) or float: -DSYN_REAL=float. The
 * double build computes the simulator's values bit for bit. The float build reduces a heading
 * outside [-pi, pi] exactly (in fixed point, to 2^-32 turn), so e_theta and the pose error stay
 * right for |theta| up to 2^31 rad, and every angle it takes a sine or cosine of lies in
 * [-pi, pi]: it has its own sine and cosine for them (the simulator's poly-path kernels, in
 * float) and its own tanh, so no libm trigonometry (nor newlib's large-angle reduction and its
 * stack), tanhf or expm1f is linked; it agrees with the simulator to the golden vectors' float
 * bound, not bit for bit. A float dt_s is the double's rounding (0.005 s becomes
 * 0.004999999888 s).
 *
 * Conventions (the simulator's):
 *   - Frames: x, y [m] in the world frame, theta [rad] counter-clockwise from +x, of any size
 *     (a measured heading may accumulate turns); v [m/s] forward, omega [rad/s]
 *     counter-clockwise. e_x, e_y: the reference's position in the robot's frame (eq. 12).
 *   - Torques [N m] at the wheels (after any gearbox), positive driving that wheel forward.
 *     The model's (eq. 9) are tau_v = tau_right + tau_left and tau_omega = tau_right -
 *     tau_left: M_v v' = tau_v / R + m_c d omega^2, M_w omega' = (l / R) tau_omega
 *     - m_c d v omega. So tau_right = (tau_v + tau_omega) / 2, tau_left = (tau_v -
 *     tau_omega) / 2, and tau_right > tau_left turns the robot counter-clockwise.
 *   - Sampling: call syn_step once every dt_s, at t_k = k dt_s, with the reference sampled at
 *     t_k and the measurement taken at t_k; apply the torques at once and hold them over
 *     [t_k, t_k + dt_s) (zero-order hold, no delay between measurement and torque: what the
 *     simulator does; a real delay is a stage of your own).
 *   - A config exported by `syntrack export-c` (syntrack_config.h) describes the controller
 *     only: the trajectory, the initial pose and the plant it was tuned on are not in it.
 *
 * Misuse: syn_step refuses (a status other than SYN_OK, and zero torques) a controller whose
 * last syn_init did not succeed or that was never initialised (SYN_NOT_INITIALISED), a kind
 * changed after syn_init (SYN_BAD_KIND), a NULL pointer (SYN_BAD_POINTER) and a non-finite
 * input or result. syn_init refuses each field outside the simulator's rules: NaN, inf (but
 * where inf means no limit), zero or negative, and values outside the plausible ranges the
 * simulator declares (dt_s, the model terms, the shaping bandwidth and lateral acceleration,
 * the torque limits: generated into syntrack_kinds.h). It checks the gains of the selected
 * kind only (it reads no other), and the shaping fields whether shaping is enabled or not, as
 * the simulator's Shaping does (bandwidth * dt_s < 2 only when enabled).
 *
 * Use:
 *     syn_controller_t ctl;
 *     if (syn_init(&ctl, &config) != SYN_OK) { ... syn_status_name(status) names the field }
 *     every dt_s:  status = syn_step(&ctl, &reference, &measurement, &output);
 *                  a status other than SYN_OK leaves safe zero torques in output.
 */
#ifndef SYNTRACK_H
#define SYNTRACK_H

#include <math.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef SYN_REAL
#define SYN_REAL double
#endif
#define SYN_IS_float 1
#define SYN_IS_double 0
#define SYN_CAT_(a, b) a##b
#define SYN_CAT(a, b) SYN_CAT_(a, b)
/* 1 when SYN_REAL is float, 0 when double */
#define SYN_SINGLE SYN_CAT(SYN_IS_, SYN_REAL)

typedef SYN_REAL syn_real_t;
/* A constant at the library's precision (for config initialisers such as syntrack_config.h) */
#define SYN_LITERAL(x) ((syn_real_t)(x))

#define SYN_VERSION "0.1.0"

/* The per-kind tables, generated from the simulator's declaration (`python -m
 * syntrack.deploy.c_tables --write`, docs/deploy.md): syn_kind_t (SYN_KIND_SYNERGETIC, ...),
 * the bounded kind's syn_attractor_t (SYN_ATTRACTOR_TANH: phi(chi) = room tanh(chi / room),
 * SYN_ATTRACTOR_RATIONAL: room chi / (room + |chi|)), each inner loop's gain struct
 * (syn_pi_gains_t, ...: syn_config_t's members synergetic, pi, computed_torque, smc and
 * synergetic_integral) and the X-macro lists of their statuses, checks and defaults. */
#include "syntrack_kinds.h"

/* The kinds a firmware links, chosen at compile time (flash): -DSYN_KINDS_ENABLED=<a set of
 * SYN_KIND_BIT>, e.g. -DSYN_KINDS_ENABLED="SYN_KIND_BIT(SYN_KIND_SYNERGETIC)" for the paper's
 * kind alone. syn_init refuses the others (SYN_BAD_KIND); their laws, their gains' checks and
 * the libm functions only they call are left out of the object code. Default: every kind.
 * (SYN_KINDS(X) is the generated list of all kinds.) */
#define SYN_KIND_OR_BIT_(kind_, name_) | SYN_KIND_BIT(kind_)
#define SYN_ALL_KINDS (0u SYN_KINDS(SYN_KIND_OR_BIT_))
#ifndef SYN_KINDS_ENABLED
#define SYN_KINDS_ENABLED SYN_ALL_KINDS
#endif
/* 1 when the kind is compiled in (a constant expression for a constant kind) */
#define SYN_KIND_ENABLED(kind) ((SYN_KIND_BIT(kind) & (unsigned)(SYN_KINDS_ENABLED)) != 0u)

typedef enum {
    SYN_DERIVATIVE_ANALYTIC = 0,          /* v_c', omega_c' through the error dynamics (16) */
    SYN_DERIVATIVE_FINITE_DIFFERENCE = 1  /* one-step backward difference, 0 at the first */
} syn_derivative_t;

/* What init and step return: X(STATUS, NAME), SYN_BAD_<FIELD> the first invalid field of the
 * config, NAME what syn_status_name gives. Each gain's status is SYN_BAD_<GROUP>_<MEMBER>
 * (SYN_BAD_PI_KP_V, "pi.kp_v"). New statuses are added at the end, so the others keep their
 * values. */
#define SYN_STATUSES(X) \
    X(SYN_OK, "ok") \
    X(SYN_BAD_POINTER, "a null pointer") \
    X(SYN_BAD_KIND, "kind") \
    X(SYN_BAD_DT_S, "dt_s") \
    X(SYN_BAD_K_X, "k_x") \
    X(SYN_BAD_K_Y, "k_y") \
    X(SYN_BAD_K_THETA, "k_theta") \
    X(SYN_BAD_DERIVATIVE, "derivative") \
    SYN_GAIN_STATUSES(X) \
    X(SYN_BAD_MODEL_CHASSIS_MASS, "model.chassis_mass_kg") \
    X(SYN_BAD_MODEL_COM_OFFSET, "model.com_offset_m") \
    X(SYN_BAD_MODEL_WHEEL_RADIUS, "model.wheel_radius_m") \
    X(SYN_BAD_MODEL_HALF_TRACK, "model.half_track_m") \
    X(SYN_BAD_MODEL_LINEAR_INERTIA, "model.linear_inertia_kg") \
    X(SYN_BAD_MODEL_ANGULAR_INERTIA, "model.angular_inertia_kgm2") \
    X(SYN_BAD_MODEL_MAX_WHEEL_TORQUE, "model.max_wheel_torque_Nm") \
    X(SYN_BAD_SHAPING_ENABLED, "shaping.enabled") \
    X(SYN_BAD_SHAPING_MAX_SPEED, "shaping.max_speed_m_s") \
    X(SYN_BAD_SHAPING_MAX_TURN_RATE, "shaping.max_turn_rate_rad_s") \
    X(SYN_BAD_SHAPING_MAX_ACCEL, "shaping.max_accel_m_s2") \
    X(SYN_BAD_SHAPING_MAX_ANGULAR_ACCEL, "shaping.max_angular_accel_rad_s2") \
    X(SYN_BAD_SHAPING_BANDWIDTH, "shaping.bandwidth_rad_s") \
    X(SYN_BAD_SHAPING_MAX_LATERAL_ACCEL, "shaping.max_lateral_accel_m_s2") \
    X(SYN_BAD_SHAPING_WITH_FINITE_DIFFERENCE, \
      "derivative: finite differences with shaping enabled") \
    SYN_RULE_STATUSES(X) \
    X(SYN_BAD_MAX_WHEEL_TORQUE, "max_wheel_torque_Nm") \
    X(SYN_BAD_INPUT, "a non-finite input")   /* step: a reference or measurement */ \
    X(SYN_BAD_OUTPUT, "a non-finite output") /* step: the law's command or torque */ \
    X(SYN_NOT_INITIALISED, "the controller: not initialised (no successful syn_init)") \
    SYN_ROBOT_STATUSES(X) /* syn_model_from_robot's parameters: "robot.mass_kg", ... */ \
    X(SYN_BAD_MODEL_VISCOUS, "model.viscous_Nm_s_rad") \
    X(SYN_BAD_MODEL_COULOMB, "model.coulomb_Nm") \
    X(SYN_TABLE_PAST_END, "k: past the end of the reference table") /* syntrack_table.h */

#define SYN_STATUS_ENUMERATOR_(status, name) status,
typedef enum {
    SYN_STATUSES(SYN_STATUS_ENUMERATOR_)
    SYN_N_STATUS
} syn_status_t;
#undef SYN_STATUS_ENUMERATOR_

/* The gain statuses' names before they were generated (syntrack 0.1.0), kept for callers. */
#define SYN_BAD_T_V_S SYN_BAD_SYNERGETIC_T_V_S
#define SYN_BAD_T_OMEGA_S SYN_BAD_SYNERGETIC_T_OMEGA_S
#define SYN_BAD_CT_K_V SYN_BAD_COMPUTED_TORQUE_K_V_RAD_S
#define SYN_BAD_CT_K_OMEGA SYN_BAD_COMPUTED_TORQUE_K_OMEGA_RAD_S
#define SYN_BAD_SMC_LAMBDA SYN_BAD_SMC_LAMBDA_RAD_S
#define SYN_BAD_SMC_ETA_V SYN_BAD_SMC_ETA_V_M_S2
#define SYN_BAD_SMC_ETA_OMEGA SYN_BAD_SMC_ETA_OMEGA_RAD_S2
#define SYN_BAD_SMC_BOUNDARY_V SYN_BAD_SMC_BOUNDARY_V_M_S
#define SYN_BAD_SMC_BOUNDARY_OMEGA SYN_BAD_SMC_BOUNDARY_OMEGA_RAD_S
#define SYN_BAD_SI_T_V_S SYN_BAD_SYNERGETIC_INTEGRAL_T_V_S
#define SYN_BAD_SI_T_OMEGA_S SYN_BAD_SYNERGETIC_INTEGRAL_T_OMEGA_S
#define SYN_BAD_SI_LAMBDA_V SYN_BAD_SYNERGETIC_INTEGRAL_LAMBDA_V_RAD_S
#define SYN_BAD_SI_LAMBDA_OMEGA SYN_BAD_SYNERGETIC_INTEGRAL_LAMBDA_OMEGA_RAD_S
#define SYN_BAD_SI_ANTI_WINDUP SYN_BAD_SYNERGETIC_INTEGRAL_ANTI_WINDUP
#define SYN_BAD_SI_ATTRACTOR SYN_BAD_SYNERGETIC_INTEGRAL_ATTRACTOR

/* The controller's model of the robot: the terms of eq. (9) it uses (robot.py's packed
 * RobotParams). syn_model_from_robot derives them from the physical parameters. With wheel
 * friction (b, c > 0) every torque law but plain PI adds its feedforward: each wheel's
 * b phi' + c tanh(phi' / SYN_COULOMB_SMOOTHING_RAD_S) at the measured phi' = (v +- l omega) / R,
 * summed into tau_v and differenced into tau_omega, before the torque limit. */
typedef struct {
    syn_real_t chassis_mass_kg;      /* m_c = m - 2 m_w */
    syn_real_t com_offset_m;         /* d */
    syn_real_t wheel_radius_m;       /* R */
    syn_real_t half_track_m;         /* l */
    syn_real_t linear_inertia_kg;    /* M_v = m + 2 I_w / R^2 */
    syn_real_t angular_inertia_kgm2; /* M_w = I + 2 l^2 I_w / R^2 */
    syn_real_t max_wheel_torque_Nm;  /* what PI's anti-windup assumes; INFINITY for none */
    syn_real_t viscous_Nm_s_rad;     /* b: each wheel's viscous friction, 0 for none */
    syn_real_t coulomb_Nm;           /* c: each wheel's Coulomb friction, 0 for none */
} syn_model_t;

/* Command shaping (shaping.py): bounds on the kinematic command, INFINITY leaves one out. */
typedef struct {
    int enabled;                           /* 0 or 1 */
    syn_real_t max_speed_m_s;
    syn_real_t max_turn_rate_rad_s;
    syn_real_t max_accel_m_s2;
    syn_real_t max_angular_accel_rad_s2;
    syn_real_t bandwidth_rad_s;            /* finite; bandwidth * dt_s < 2 */
    syn_real_t max_lateral_accel_m_s2;
} syn_shaping_t;

typedef struct {
    syn_kind_t kind;
    syn_real_t dt_s;                 /* the control period */
    syn_real_t k_x;                  /* [1/s] */
    syn_real_t k_y;                  /* [m^2/s] */
    syn_real_t k_theta;              /* [m^2] */
    syn_derivative_t derivative;     /* how a torque law gets v_c', omega_c' */
    /* The inner loops' gains (syntrack_kinds.h): synergetic (T_v_s, T_omega_s), pi (kp [N m s/m],
     * [N m s/rad], ki = kp * bandwidth * integral_ratio, feedforward 0 or 1: the inertial
     * feedforward of v_c', omega_c'), computed_torque, smc and synergetic_integral (the integral
     * and bounded kinds: T_v_s, T_omega_s, lambda = integral_ratio / T, anti_windup 0 or 1:
     * conditional integration against the model's limit, attractor: the bounded kind's
     * syn_attractor_t, which the integral kind ignores); a kind reads its own. */
    SYN_GAIN_MEMBERS
    syn_model_t model;               /* what a torque law believes about the robot */
    syn_shaping_t shaping;
    syn_real_t max_wheel_torque_Nm;  /* per-wheel limit of the output torque; INFINITY none */
} syn_config_t;

/* The reference at this control period: pose, velocities and their rates (the planner's). */
typedef struct {
    syn_real_t x_m, y_m, theta_rad;
    syn_real_t v_m_s, omega_rad_s;
    syn_real_t dv_m_s2, domega_rad_s2;
} syn_reference_t;

/* What the robot measures (or estimates): pose of the axle midpoint, body velocities. */
typedef struct {
    syn_real_t x_m, y_m, theta_rad;
    syn_real_t v_m_s, omega_rad_s;
} syn_measurement_t;

#define SYN_SAT_RIGHT 1u  /* the right wheel's torque was limited */
#define SYN_SAT_LEFT 2u

typedef struct {
    syn_real_t tau_right_Nm, tau_left_Nm;          /* to apply: limited to max_wheel_torque */
    syn_real_t tau_right_cmd_Nm, tau_left_cmd_Nm;  /* the law's, before the limit */
    syn_real_t v_c_m_s, omega_c_rad_s;             /* the command the inner loop tracks */
    syn_real_t e_x_m, e_y_m, e_theta_rad;          /* pose error (12), e_theta in (-pi, pi] */
    syn_real_t lyapunov;                           /* V (17) [m^2] */
    unsigned int saturated;                        /* SYN_SAT_RIGHT | SYN_SAT_LEFT */
} syn_output_t;

/* What the controller carries from one period to the next (the simulator's layout.py S_*). */
typedef struct {
    syn_real_t prev_v_c_m_s, prev_omega_c_rad_s;  /* finite-difference memory */
    int has_prev;
    syn_real_t int_v_Nm, int_omega_Nm;            /* PI integrators [N m]; the integral and
                                                     bounded kinds' z_v [m], z_omega [rad] */
    syn_real_t shaped_v_m_s, shaped_omega_rad_s;  /* the shaped command (v_s, omega_s) */
    int shaped_init;                              /* 0 until the first shaped step */
} syn_memory_t;

/* Allocate it where you like (static, stack); syn_init fills it. */
typedef struct {
    syn_config_t config;
    syn_memory_t memory;
    unsigned int initialised; /* SYN_INITIALISED after a successful syn_init (read it with
                                 syn_is_initialised) */
} syn_controller_t;
#define SYN_INITIALISED 0x53594E31u /* "SYN1": unlikely in memory never initialised */

/* Validate every field of *config (the first bad one is returned) and start from rest. The
 * controller is marked uninitialised first: after a refusal syn_step refuses it too. */
syn_status_t syn_init(syn_controller_t *controller, const syn_config_t *config);

/* 1 when the last syn_init of *controller succeeded, else 0 (and 0 for NULL). */
int syn_is_initialised(const syn_controller_t *controller);

/* Forget the memory (as after syn_init); the config and the initialised mark stay. */
void syn_reset(syn_controller_t *controller);

/* One control period. A status other than SYN_OK (SYN_NOT_INITIALISED, SYN_BAD_KIND,
 * SYN_BAD_POINTER, SYN_BAD_INPUT, SYN_BAD_OUTPUT) leaves zero torques and commands in the
 * output (never NaN; nothing is written for a NULL output) and the memory as it was. */
syn_status_t syn_step(syn_controller_t *controller, const syn_reference_t *reference,
                      const syn_measurement_t *measurement, syn_output_t *output);

/* The field or condition a status names ("k_x", "model.wheel_radius_m", "ok", ...). */
const char *syn_status_name(syn_status_t status);

/* The model terms from the physical parameters (robot.py's RobotParams; SI units, each within
 * the simulator's plausible range). Returns SYN_BAD_ROBOT_<PARAMETER> naming the first bad
 * one ("robot.chassis_inertia_kgm2"; two wheels weighing the whole robot:
 * "robot.wheel_mass_kg", as the simulator says). The wheel friction is set to 0 (none): set
 * model->viscous_Nm_s_rad and model->coulomb_Nm afterwards for a robot with friction. */
syn_status_t syn_model_from_robot(syn_model_t *model, syn_real_t mass_kg,
                                  syn_real_t wheel_mass_kg, syn_real_t chassis_inertia_kgm2,
                                  syn_real_t wheel_inertia_kgm2,
                                  syn_real_t wheel_diameter_inertia_kgm2,
                                  syn_real_t com_offset_m, syn_real_t wheel_radius_m,
                                  syn_real_t half_track_m, syn_real_t max_wheel_torque_Nm);

/* The paper's default config (Sec. IV robot, synergetic cascade, dt 5 ms, no limits). */
void syn_config_default(syn_config_t *config);

/* Reference generators (examples, tests): the paper's square (26) and figure-eight (27)
 * sampled at t_s [s]. The time is a double in both builds: pass t_k = k * dt_s computed in
 * double (k an integer count), not a float sum, so the phase keeps its precision over hours
 * (a float time is off by its ulp, 4 ms at 36000 s); the float build reduces the phase w t
 * in double before sinf/cosf. Where the reference speed vanishes the simulator's rule applies
 * (trajectories.py): theta_r is the heading of p'' (the square at t = 0: -pi/4, with
 * v_r' = 2 sqrt(2) a w^2, whatever *theta_hold_rad holds), else that of p'''; only where p',
 * p'' and p''' all vanish is theta_r held from *theta_hold_rad. *theta_hold_rad is then set
 * to theta_r (start it at 0): call them in time order for one trajectory. A NULL pointer:
 * SYN_BAD_POINTER, nothing written. */
syn_status_t syn_reference_square(syn_reference_t *reference, syn_real_t amplitude_m,
                                  syn_real_t frequency_rad_s, double t_s,
                                  syn_real_t *theta_hold_rad);
syn_status_t syn_reference_figure_eight(syn_reference_t *reference, syn_real_t amplitude_m,
                                        syn_real_t frequency_rad_s, double t_s,
                                        syn_real_t *theta_hold_rad);

/* The unicycle reference from the position's first three derivatives, dx = (x', x'', x''')
 * and dy likewise (the simulator's trajectories.unicycle_reference, with its rule where
 * v_r = 0); SYN_BAD_POINTER for a NULL pointer. */
syn_status_t syn_reference_from_derivatives(syn_reference_t *reference, syn_real_t x_m,
                                            syn_real_t y_m, const syn_real_t dx[3],
                                            const syn_real_t dy[3], syn_real_t *theta_hold_rad);

#ifdef __cplusplus
}
#endif

#endif /* SYNTRACK_H */
