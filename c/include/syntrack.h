/*
 * syntrack: the cascade trajectory-tracking controller of a differential-drive robot, in C99.
 *
 * The controller side of one control period, exactly as the simulator (syntrack, numba
 * kernels) computes it: pose error (eq. 12), the Lyapunov kinematic law (eq. 19) and V
 * (eq. 17), the analytic v_c', omega_c' (erratum 6) or a backward difference, the optional
 * command shaping with its exact rate, one of the cascade inner loops (synergetic eq. 25
 * corrected, PI with anti-windup, backstepping computed torque, sliding mode, the synergetic
 * loop with integral macro-variables and its bounded-attractor variant) through the
 * inverse dynamics of eq. (9), the torque split and the per-wheel torque limit.
 *
 * No dynamic memory, no global state, no I/O; depends on <math.h> only; reentrant (every
 * function works on the structures it is given). SI units throughout, in the names.
 *
 * Precision: SYN_REAL selects the type, double (default) or float: -DSYN_REAL=float. The
 * double build computes the simulator's values bit for bit; the float build also wraps the
 * measured heading before sinf/cosf (keeping libm off its large-angle path and its stack).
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

/* The controller kinds: the codes of the simulator's registry (controllers/layout.py). */
typedef enum {
    SYN_KIND_KINEMATIC = 0,        /* law (19) alone: a velocity command, no torques */
    SYN_KIND_SYNERGETIC = 1,       /* the paper's cascade, eq. (25) corrected */
    SYN_KIND_PI = 2,               /* PI velocity loops, feedforward, back-calculation */
    SYN_KIND_COMPUTED_TORQUE = 3,  /* backstepping computed torque (Fierro & Lewis) */
    SYN_KIND_SMC = 4,              /* sliding mode with a boundary layer */
    SYN_KIND_SYNERGETIC_INTEGRAL = 5, /* integral macro-variables psi = e + lambda z */
    SYN_KIND_SYNERGETIC_BOUNDED = 6   /* the same with a bounded attractor per wheel */
} syn_kind_t;

/* The bounded kind's attractor phi (controllers/synergetic_bounded.py ATTRACTORS). */
typedef enum {
    SYN_ATTRACTOR_TANH = 0,    /* phi(chi) = room tanh(chi / room) */
    SYN_ATTRACTOR_RATIONAL = 1 /* phi(chi) = room chi / (room + |chi|) */
} syn_attractor_t;

typedef enum {
    SYN_DERIVATIVE_ANALYTIC = 0,          /* v_c', omega_c' through the error dynamics (16) */
    SYN_DERIVATIVE_FINITE_DIFFERENCE = 1  /* one-step backward difference, 0 at the first */
} syn_derivative_t;

/* What init and step return. SYN_BAD_<FIELD>: the first invalid field of the config. */
typedef enum {
    SYN_OK = 0,
    SYN_BAD_POINTER,
    SYN_BAD_KIND,
    SYN_BAD_DT_S,
    SYN_BAD_K_X,
    SYN_BAD_K_Y,
    SYN_BAD_K_THETA,
    SYN_BAD_DERIVATIVE,
    SYN_BAD_T_V_S,
    SYN_BAD_T_OMEGA_S,
    SYN_BAD_PI_KP_V,
    SYN_BAD_PI_KP_OMEGA,
    SYN_BAD_PI_KI_V,
    SYN_BAD_PI_KI_OMEGA,
    SYN_BAD_PI_FEEDFORWARD,
    SYN_BAD_CT_K_V,
    SYN_BAD_CT_K_OMEGA,
    SYN_BAD_SMC_LAMBDA,
    SYN_BAD_SMC_ETA_V,
    SYN_BAD_SMC_ETA_OMEGA,
    SYN_BAD_SMC_BOUNDARY_V,
    SYN_BAD_SMC_BOUNDARY_OMEGA,
    SYN_BAD_SI_T_V_S,
    SYN_BAD_SI_T_OMEGA_S,
    SYN_BAD_SI_LAMBDA_V,
    SYN_BAD_SI_LAMBDA_OMEGA,
    SYN_BAD_SI_ANTI_WINDUP,
    SYN_BAD_SI_ATTRACTOR,
    SYN_BAD_MODEL_CHASSIS_MASS,
    SYN_BAD_MODEL_COM_OFFSET,
    SYN_BAD_MODEL_WHEEL_RADIUS,
    SYN_BAD_MODEL_HALF_TRACK,
    SYN_BAD_MODEL_LINEAR_INERTIA,
    SYN_BAD_MODEL_ANGULAR_INERTIA,
    SYN_BAD_MODEL_MAX_WHEEL_TORQUE,
    SYN_BAD_SHAPING_ENABLED,
    SYN_BAD_SHAPING_MAX_SPEED,
    SYN_BAD_SHAPING_MAX_TURN_RATE,
    SYN_BAD_SHAPING_MAX_ACCEL,
    SYN_BAD_SHAPING_MAX_ANGULAR_ACCEL,
    SYN_BAD_SHAPING_BANDWIDTH,
    SYN_BAD_SHAPING_MAX_LATERAL_ACCEL,
    SYN_BAD_SHAPING_WITH_FINITE_DIFFERENCE,
    SYN_BAD_PI_FINITE_DIFFERENCE_WITHOUT_FEEDFORWARD,
    SYN_BAD_MAX_WHEEL_TORQUE,
    SYN_BAD_INPUT,   /* step: a non-finite reference or measurement */
    SYN_BAD_OUTPUT,  /* step: the law gave a non-finite command or torque */
    SYN_N_STATUS
} syn_status_t;

/* The controller's model of the robot: the terms of eq. (9) it uses (robot.py's packed
 * RobotParams). syn_model_from_robot derives them from the physical parameters. */
typedef struct {
    syn_real_t chassis_mass_kg;      /* m_c = m - 2 m_w */
    syn_real_t com_offset_m;         /* d */
    syn_real_t wheel_radius_m;       /* R */
    syn_real_t half_track_m;         /* l */
    syn_real_t linear_inertia_kg;    /* M_v = m + 2 I_w / R^2 */
    syn_real_t angular_inertia_kgm2; /* M_w = I + 2 l^2 I_w / R^2 */
    syn_real_t max_wheel_torque_Nm;  /* what PI's anti-windup assumes; INFINITY for none */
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
    struct { syn_real_t T_v_s, T_omega_s; } synergetic;
    struct {                         /* kp [N m s/m], [N m s/rad]; ki = kp * integral corner */
        syn_real_t kp_v, kp_omega, ki_v, ki_omega;
        int feedforward;             /* 0 or 1: inertial feedforward of v_c', omega_c' */
    } pi;
    struct { syn_real_t K_v_rad_s, K_omega_rad_s; } computed_torque;
    struct {
        syn_real_t lambda_rad_s, eta_v_m_s2, eta_omega_rad_s2;
        syn_real_t boundary_v_m_s, boundary_omega_rad_s;
    } smc;
    struct {                         /* SYN_KIND_SYNERGETIC_INTEGRAL and _BOUNDED */
        syn_real_t T_v_s, T_omega_s;               /* the attractor's time constants [s] */
        syn_real_t lambda_v_rad_s, lambda_omega_rad_s; /* integral rate: integral_ratio / T */
        int anti_windup;             /* 0 or 1: conditional integration vs model's limit */
        int attractor;               /* syn_attractor_t: the bounded kind's phi (the integral
                                        kind ignores it) */
    } synergetic_integral;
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
} syn_controller_t;

/* Validate every field of *config (the first bad one is returned) and start from rest. */
syn_status_t syn_init(syn_controller_t *controller, const syn_config_t *config);

/* Forget the memory (as after syn_init); the config stays. */
void syn_reset(syn_controller_t *controller);

/* One control period. On SYN_BAD_INPUT or SYN_BAD_OUTPUT the output holds zero torques and
 * commands (never NaN) and the memory is left as it was. */
syn_status_t syn_step(syn_controller_t *controller, const syn_reference_t *reference,
                      const syn_measurement_t *measurement, syn_output_t *output);

/* The field or condition a status names ("k_x", "model.wheel_radius_m", "ok", ...). */
const char *syn_status_name(syn_status_t status);

/* The model terms from the physical parameters (robot.py's RobotParams; SI units).
 * Returns SYN_BAD_MODEL_* naming the first impossible one (e.g. no chassis mass left). */
syn_status_t syn_model_from_robot(syn_model_t *model, syn_real_t mass_kg,
                                  syn_real_t wheel_mass_kg, syn_real_t chassis_inertia_kgm2,
                                  syn_real_t wheel_inertia_kgm2,
                                  syn_real_t wheel_diameter_inertia_kgm2,
                                  syn_real_t com_offset_m, syn_real_t wheel_radius_m,
                                  syn_real_t half_track_m, syn_real_t max_wheel_torque_Nm);

/* The paper's default config (Sec. IV robot, synergetic cascade, dt 5 ms, no limits). */
void syn_config_default(syn_config_t *config);

/* Reference generators (examples, tests): the paper's square (26) and figure-eight (27)
 * sampled at t_s. theta where the reference stands still is held from *theta_hold_rad, which
 * is updated (start it at 0): call them in time order for one trajectory. */
void syn_reference_square(syn_reference_t *reference, syn_real_t amplitude_m,
                          syn_real_t frequency_rad_s, syn_real_t t_s,
                          syn_real_t *theta_hold_rad);
void syn_reference_figure_eight(syn_reference_t *reference, syn_real_t amplitude_m,
                                syn_real_t frequency_rad_s, syn_real_t t_s,
                                syn_real_t *theta_hold_rad);

/* The unicycle reference from the position's first three derivatives (the simulator's
 * trajectories.unicycle_reference rule where v_r = 0). */
void syn_reference_from_derivatives(syn_reference_t *reference, syn_real_t x_m, syn_real_t y_m,
                                    const syn_real_t dx[3], const syn_real_t dy[3],
                                    syn_real_t *theta_hold_rad);

#ifdef __cplusplus
}
#endif

#endif /* SYNTRACK_H */
