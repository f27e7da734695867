/* syntrack_kinds.h: the controller kinds' tables, generated from the simulator's
 * declaration (the controller registry, syntrack/deploy/config.py) by
 *     python -m syntrack.deploy.c_tables --write
 * Do not edit: change the declaration and regenerate. Included by syntrack.h, which
 * expands these lists into syn_config_t and syn_status_t. */
#ifndef SYNTRACK_KINDS_H
#define SYNTRACK_KINDS_H

/* The controller kinds with a C port: the codes of the simulator's registry, each
 * with its controller.kind and the registry's description. */
typedef enum {
    /* kinematic: The law (19) alone, on the kinematic plant ("kinematic-ideal" is the same). */
    SYN_KIND_KINEMATIC = 0,
    /* cascade-synergetic: The paper's cascade. */
    SYN_KIND_SYNERGETIC = 1,
    /* cascade-pi: PI velocity loops. */
    SYN_KIND_PI = 2,
    /* cascade-computed-torque: Backstepping computed torque. */
    SYN_KIND_COMPUTED_TORQUE = 3,
    /* cascade-smc: Sliding mode. */
    SYN_KIND_SMC = 4,
    /* cascade-synergetic-integral: Synergetic inner loop with integral macro-variables
       (docs/synergetic-extensions.md). */
    SYN_KIND_SYNERGETIC_INTEGRAL = 5,
    /* cascade-synergetic-bounded: Bounded synergetic attractor with integral action
       (docs/synergetic-extensions.md). */
    SYN_KIND_SYNERGETIC_BOUNDED = 6
} syn_kind_t;

/* A kind's bit in a set of kinds (every code is below 32). */
#define SYN_KIND_BIT(kind) (1u << (unsigned)(kind))

/* X(KIND, NAME): every kind, its name as a string. */
#define SYN_KINDS(X) \
    X(SYN_KIND_KINEMATIC, "kinematic") \
    X(SYN_KIND_SYNERGETIC, "synergetic") \
    X(SYN_KIND_PI, "pi") \
    X(SYN_KIND_COMPUTED_TORQUE, "computed_torque") \
    X(SYN_KIND_SMC, "smc") \
    X(SYN_KIND_SYNERGETIC_INTEGRAL, "synergetic_integral") \
    X(SYN_KIND_SYNERGETIC_BOUNDED, "synergetic_bounded")

/* synergetic_integral.attractor: the choices of the Python field, coded in order. */
typedef enum {
    SYN_ATTRACTOR_TANH = 0, /* "tanh" */
    SYN_ATTRACTOR_RATIONAL = 1 /* "rational" */
} syn_attractor_t;
#define SYN_ATTRACTOR_VALID(x) ((x) == SYN_ATTRACTOR_TANH || (x) == SYN_ATTRACTOR_RATIONAL)

/* Each inner loop's gains: syn_config_t's member of the same name. */
typedef struct { /* SYN_KIND_SYNERGETIC */
    syn_real_t T_v_s; /* [s] */
    syn_real_t T_omega_s; /* [s] */
} syn_synergetic_gains_t;

typedef struct { /* SYN_KIND_PI */
    syn_real_t kp_v; /* derived from the Python gains by the kind's pack */
    syn_real_t kp_omega; /* derived from the Python gains by the kind's pack */
    syn_real_t ki_v; /* derived from the Python gains by the kind's pack */
    syn_real_t ki_omega; /* derived from the Python gains by the kind's pack */
    int feedforward; /* 0 or 1 */
} syn_pi_gains_t;

typedef struct { /* SYN_KIND_COMPUTED_TORQUE */
    syn_real_t K_v_rad_s; /* [rad/s] */
    syn_real_t K_omega_rad_s; /* [rad/s] */
} syn_computed_torque_gains_t;

typedef struct { /* SYN_KIND_SMC */
    syn_real_t lambda_rad_s; /* [rad/s] */
    syn_real_t eta_v_m_s2; /* [m/s^2] */
    syn_real_t eta_omega_rad_s2; /* [rad/s^2] */
    syn_real_t boundary_v_m_s; /* [m/s] */
    syn_real_t boundary_omega_rad_s; /* [rad/s] */
} syn_smc_gains_t;

typedef struct { /* SYN_KIND_SYNERGETIC_INTEGRAL, SYN_KIND_SYNERGETIC_BOUNDED */
    syn_real_t T_v_s; /* [s] */
    syn_real_t T_omega_s; /* [s] */
    syn_real_t lambda_v_rad_s; /* derived from the Python gains by the kind's pack */
    syn_real_t lambda_omega_rad_s; /* derived from the Python gains by the kind's pack */
    int anti_windup; /* 0 or 1 */
    int attractor; /* syn_attractor_t */
} syn_synergetic_integral_gains_t;

/* The gain structs' members of syn_config_t, in this order. */
#define SYN_GAIN_MEMBERS \
    syn_synergetic_gains_t synergetic; \
    syn_pi_gains_t pi; \
    syn_computed_torque_gains_t computed_torque; \
    syn_smc_gains_t smc; \
    syn_synergetic_integral_gains_t synergetic_integral;

/* X(GROUP, MEMBER, IS_INT): every gain member, 1 for an int. */
#define SYN_GAIN_FIELDS(X) \
    X(synergetic, T_v_s, 0) \
    X(synergetic, T_omega_s, 0) \
    X(pi, kp_v, 0) \
    X(pi, kp_omega, 0) \
    X(pi, ki_v, 0) \
    X(pi, ki_omega, 0) \
    X(pi, feedforward, 1) \
    X(computed_torque, K_v_rad_s, 0) \
    X(computed_torque, K_omega_rad_s, 0) \
    X(smc, lambda_rad_s, 0) \
    X(smc, eta_v_m_s2, 0) \
    X(smc, eta_omega_rad_s2, 0) \
    X(smc, boundary_v_m_s, 0) \
    X(smc, boundary_omega_rad_s, 0) \
    X(synergetic_integral, T_v_s, 0) \
    X(synergetic_integral, T_omega_s, 0) \
    X(synergetic_integral, lambda_v_rad_s, 0) \
    X(synergetic_integral, lambda_omega_rad_s, 0) \
    X(synergetic_integral, anti_windup, 1) \
    X(synergetic_integral, attractor, 1)

/* X(STATUS, NAME): the gains' syn_status_t, "group.member" their name. */
#define SYN_GAIN_STATUSES(X) \
    X(SYN_BAD_SYNERGETIC_T_V_S, "synergetic.T_v_s") \
    X(SYN_BAD_SYNERGETIC_T_OMEGA_S, "synergetic.T_omega_s") \
    X(SYN_BAD_PI_KP_V, "pi.kp_v") \
    X(SYN_BAD_PI_KP_OMEGA, "pi.kp_omega") \
    X(SYN_BAD_PI_KI_V, "pi.ki_v") \
    X(SYN_BAD_PI_KI_OMEGA, "pi.ki_omega") \
    X(SYN_BAD_PI_FEEDFORWARD, "pi.feedforward") \
    X(SYN_BAD_COMPUTED_TORQUE_K_V_RAD_S, "computed_torque.K_v_rad_s") \
    X(SYN_BAD_COMPUTED_TORQUE_K_OMEGA_RAD_S, "computed_torque.K_omega_rad_s") \
    X(SYN_BAD_SMC_LAMBDA_RAD_S, "smc.lambda_rad_s") \
    X(SYN_BAD_SMC_ETA_V_M_S2, "smc.eta_v_m_s2") \
    X(SYN_BAD_SMC_ETA_OMEGA_RAD_S2, "smc.eta_omega_rad_s2") \
    X(SYN_BAD_SMC_BOUNDARY_V_M_S, "smc.boundary_v_m_s") \
    X(SYN_BAD_SMC_BOUNDARY_OMEGA_RAD_S, "smc.boundary_omega_rad_s") \
    X(SYN_BAD_SYNERGETIC_INTEGRAL_T_V_S, "synergetic_integral.T_v_s") \
    X(SYN_BAD_SYNERGETIC_INTEGRAL_T_OMEGA_S, "synergetic_integral.T_omega_s") \
    X(SYN_BAD_SYNERGETIC_INTEGRAL_LAMBDA_V_RAD_S, "synergetic_integral.lambda_v_rad_s") \
    X(SYN_BAD_SYNERGETIC_INTEGRAL_LAMBDA_OMEGA_RAD_S, "synergetic_integral.lambda_omega_rad_s") \
    X(SYN_BAD_SYNERGETIC_INTEGRAL_ANTI_WINDUP, "synergetic_integral.anti_windup") \
    X(SYN_BAD_SYNERGETIC_INTEGRAL_ATTRACTOR, "synergetic_integral.attractor")

/* X(STATUS, NAME): a kind's combination rules (SYN_FINITE_DIFFERENCE_NEEDS). */
#define SYN_RULE_STATUSES(X) \
    X(SYN_BAD_PI_FINITE_DIFFERENCE_WITHOUT_FEEDFORWARD, "derivative: finite differences with pi.feedforward = 0")

/* X(KINDS, TEST, GROUP, MEMBER, STATUS, LOW, HIGH): syn_init's checks of the
 * gains, in order, each for the kinds that have it (KINDS: a set of SYN_KIND_BIT);
 * TEST(value, LOW, HIGH) is syn_config.c's positive (finite, > 0, within the
 * plausible range [LOW, HIGH] the field declares: 0 and INFINITY where none), flag
 * (0 or 1) or choice (an enum's code, LOW .. HIGH). */
#define SYN_GAIN_CHECKS(X) \
    X(SYN_KIND_BIT(SYN_KIND_SYNERGETIC), positive, synergetic, T_v_s, SYN_BAD_SYNERGETIC_T_V_S, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_SYNERGETIC), positive, synergetic, T_omega_s, SYN_BAD_SYNERGETIC_T_OMEGA_S, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_PI), positive, pi, kp_v, SYN_BAD_PI_KP_V, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_PI), positive, pi, kp_omega, SYN_BAD_PI_KP_OMEGA, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_PI), positive, pi, ki_v, SYN_BAD_PI_KI_V, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_PI), positive, pi, ki_omega, SYN_BAD_PI_KI_OMEGA, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_PI), flag, pi, feedforward, SYN_BAD_PI_FEEDFORWARD, 0, 1) \
    X(SYN_KIND_BIT(SYN_KIND_COMPUTED_TORQUE), positive, computed_torque, K_v_rad_s, SYN_BAD_COMPUTED_TORQUE_K_V_RAD_S, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_COMPUTED_TORQUE), positive, computed_torque, K_omega_rad_s, SYN_BAD_COMPUTED_TORQUE_K_OMEGA_RAD_S, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_SMC), positive, smc, lambda_rad_s, SYN_BAD_SMC_LAMBDA_RAD_S, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_SMC), positive, smc, eta_v_m_s2, SYN_BAD_SMC_ETA_V_M_S2, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_SMC), positive, smc, eta_omega_rad_s2, SYN_BAD_SMC_ETA_OMEGA_RAD_S2, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_SMC), positive, smc, boundary_v_m_s, SYN_BAD_SMC_BOUNDARY_V_M_S, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_SMC), positive, smc, boundary_omega_rad_s, SYN_BAD_SMC_BOUNDARY_OMEGA_RAD_S, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_SYNERGETIC_INTEGRAL) | SYN_KIND_BIT(SYN_KIND_SYNERGETIC_BOUNDED), positive, synergetic_integral, T_v_s, SYN_BAD_SYNERGETIC_INTEGRAL_T_V_S, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_SYNERGETIC_INTEGRAL) | SYN_KIND_BIT(SYN_KIND_SYNERGETIC_BOUNDED), positive, synergetic_integral, T_omega_s, SYN_BAD_SYNERGETIC_INTEGRAL_T_OMEGA_S, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_SYNERGETIC_INTEGRAL) | SYN_KIND_BIT(SYN_KIND_SYNERGETIC_BOUNDED), positive, synergetic_integral, lambda_v_rad_s, SYN_BAD_SYNERGETIC_INTEGRAL_LAMBDA_V_RAD_S, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_SYNERGETIC_INTEGRAL) | SYN_KIND_BIT(SYN_KIND_SYNERGETIC_BOUNDED), positive, synergetic_integral, lambda_omega_rad_s, SYN_BAD_SYNERGETIC_INTEGRAL_LAMBDA_OMEGA_RAD_S, SYN_LITERAL(0.0), SYN_LITERAL(INFINITY)) \
    X(SYN_KIND_BIT(SYN_KIND_SYNERGETIC_INTEGRAL) | SYN_KIND_BIT(SYN_KIND_SYNERGETIC_BOUNDED), flag, synergetic_integral, anti_windup, SYN_BAD_SYNERGETIC_INTEGRAL_ANTI_WINDUP, 0, 1) \
    X(SYN_KIND_BIT(SYN_KIND_SYNERGETIC_BOUNDED), choice, synergetic_integral, attractor, SYN_BAD_SYNERGETIC_INTEGRAL_ATTRACTOR, 0, 1)

/* X(KIND, GROUP, MEMBER, STATUS): with SYN_DERIVATIVE_FINITE_DIFFERENCE the
 * kind needs the flag set (its Python class refuses it off); checked after its
 * gains. */
#define SYN_FINITE_DIFFERENCE_NEEDS(X) \
    X(SYN_KIND_PI, pi, feedforward, SYN_BAD_PI_FINITE_DIFFERENCE_WITHOUT_FEEDFORWARD)

/* X(GROUP, MEMBER, VALUE): syn_config_default's gains, each kind's default. */
#define SYN_GAIN_DEFAULTS(X) \
    X(synergetic, T_v_s, SYN_LITERAL(0.1)) \
    X(synergetic, T_omega_s, SYN_LITERAL(0.1)) \
    X(pi, kp_v, SYN_LITERAL(26.837820512820514)) \
    X(pi, kp_omega, SYN_LITERAL(4.996533051907441)) \
    X(pi, ki_v, SYN_LITERAL(67.09455128205128)) \
    X(pi, ki_omega, SYN_LITERAL(12.491332629768603)) \
    X(pi, feedforward, 1) \
    X(computed_torque, K_v_rad_s, SYN_LITERAL(10.0)) \
    X(computed_torque, K_omega_rad_s, SYN_LITERAL(10.0)) \
    X(smc, lambda_rad_s, SYN_LITERAL(10.0)) \
    X(smc, eta_v_m_s2, SYN_LITERAL(0.16)) \
    X(smc, eta_omega_rad_s2, SYN_LITERAL(5.4)) \
    X(smc, boundary_v_m_s, SYN_LITERAL(0.02)) \
    X(smc, boundary_omega_rad_s, SYN_LITERAL(0.5)) \
    X(synergetic_integral, T_v_s, SYN_LITERAL(0.1)) \
    X(synergetic_integral, T_omega_s, SYN_LITERAL(0.1)) \
    X(synergetic_integral, lambda_v_rad_s, SYN_LITERAL(20.0)) \
    X(synergetic_integral, lambda_omega_rad_s, SYN_LITERAL(20.0)) \
    X(synergetic_integral, anti_windup, 1) \
    X(synergetic_integral, attractor, SYN_ATTRACTOR_TANH)

/* SYN_VALID_<MEMBER>(x): syn_init's test of each real member every kind shares, the
 * simulator's rule (c_ranges.py): within (finite, > 0, in [low, high]),
 * within_or_inf (+inf: no limit) or within_or_zero (0: no friction),
 * syn_config.c's. */
#define SYN_VALID_DT_S(x) within((x), SYN_LITERAL(1e-09), SYN_LITERAL(10000.0))
#define SYN_VALID_K_X(x) within((x), SYN_LITERAL(0.0), SYN_LITERAL(INFINITY))
#define SYN_VALID_K_Y(x) within((x), SYN_LITERAL(0.0), SYN_LITERAL(INFINITY))
#define SYN_VALID_K_THETA(x) within((x), SYN_LITERAL(0.0), SYN_LITERAL(INFINITY))
#define SYN_VALID_MODEL_CHASSIS_MASS_KG(x) within((x), SYN_LITERAL(0.0), SYN_LITERAL(99999.9998))
#define SYN_VALID_MODEL_COM_OFFSET_M(x) within((x), SYN_LITERAL(1e-06), SYN_LITERAL(100.0))
#define SYN_VALID_MODEL_WHEEL_RADIUS_M(x) within((x), SYN_LITERAL(0.0001), SYN_LITERAL(10.0))
#define SYN_VALID_MODEL_HALF_TRACK_M(x) within((x), SYN_LITERAL(0.0001), SYN_LITERAL(100.0))
#define SYN_VALID_MODEL_LINEAR_INERTIA_KG(x) within((x), SYN_LITERAL(0.001000000002), SYN_LITERAL(2000000100000.0))
#define SYN_VALID_MODEL_ANGULAR_INERTIA_KGM2(x) within((x), SYN_LITERAL(0.0), SYN_LITERAL(2.000000100102e+16))
#define SYN_VALID_MODEL_MAX_WHEEL_TORQUE_NM(x) within_or_inf((x), SYN_LITERAL(1e-06), SYN_LITERAL(1000000.0))
#define SYN_VALID_MODEL_VISCOUS_NM_S_RAD(x) within_or_zero((x), SYN_LITERAL(0.0), SYN_LITERAL(10000.0))
#define SYN_VALID_MODEL_COULOMB_NM(x) within_or_zero((x), SYN_LITERAL(0.0), SYN_LITERAL(1000000.0))
#define SYN_VALID_SHAPING_MAX_SPEED_M_S(x) within_or_inf((x), SYN_LITERAL(0.0), SYN_LITERAL(INFINITY))
#define SYN_VALID_SHAPING_MAX_TURN_RATE_RAD_S(x) within_or_inf((x), SYN_LITERAL(0.0), SYN_LITERAL(INFINITY))
#define SYN_VALID_SHAPING_MAX_ACCEL_M_S2(x) within_or_inf((x), SYN_LITERAL(0.0), SYN_LITERAL(INFINITY))
#define SYN_VALID_SHAPING_MAX_ANGULAR_ACCEL_RAD_S2(x) within_or_inf((x), SYN_LITERAL(0.0), SYN_LITERAL(INFINITY))
#define SYN_VALID_SHAPING_BANDWIDTH_RAD_S(x) within((x), SYN_LITERAL(0.001), SYN_LITERAL(1000000.0))
#define SYN_VALID_SHAPING_MAX_LATERAL_ACCEL_M_S2(x) within_or_inf((x), SYN_LITERAL(1e-06), SYN_LITERAL(1000000.0))
#define SYN_VALID_MAX_WHEEL_TORQUE_NM(x) within_or_inf((x), SYN_LITERAL(1e-06), SYN_LITERAL(1000000.0))

/* X(STATUS, NAME): syn_model_from_robot's statuses, one a physical parameter
 * (robot.py's RobotParams, its order). */
#define SYN_ROBOT_STATUSES(X) \
    X(SYN_BAD_ROBOT_MASS_KG, "robot.mass_kg") \
    X(SYN_BAD_ROBOT_WHEEL_MASS_KG, "robot.wheel_mass_kg") \
    X(SYN_BAD_ROBOT_CHASSIS_INERTIA_KGM2, "robot.chassis_inertia_kgm2") \
    X(SYN_BAD_ROBOT_WHEEL_INERTIA_KGM2, "robot.wheel_inertia_kgm2") \
    X(SYN_BAD_ROBOT_WHEEL_DIAMETER_INERTIA_KGM2, "robot.wheel_diameter_inertia_kgm2") \
    X(SYN_BAD_ROBOT_COM_OFFSET_M, "robot.com_offset_m") \
    X(SYN_BAD_ROBOT_WHEEL_RADIUS_M, "robot.wheel_radius_m") \
    X(SYN_BAD_ROBOT_HALF_TRACK_M, "robot.half_track_m") \
    X(SYN_BAD_ROBOT_MAX_WHEEL_TORQUE_NM, "robot.max_wheel_torque_Nm")

/* X(PARAMETER, STATUS, TEST, LOW, HIGH): syn_model_from_robot's checks, in order;
 * PARAMETER its argument of the field's name, TEST(value, LOW, HIGH) as above. */
#define SYN_ROBOT_CHECKS(X) \
    X(mass_kg, SYN_BAD_ROBOT_MASS_KG, within, SYN_LITERAL(0.001), SYN_LITERAL(100000.0)) \
    X(wheel_mass_kg, SYN_BAD_ROBOT_WHEEL_MASS_KG, within, SYN_LITERAL(0.0001), SYN_LITERAL(10000.0)) \
    X(chassis_inertia_kgm2, SYN_BAD_ROBOT_CHASSIS_INERTIA_KGM2, within, SYN_LITERAL(1e-08), SYN_LITERAL(1000000.0)) \
    X(wheel_inertia_kgm2, SYN_BAD_ROBOT_WHEEL_INERTIA_KGM2, within, SYN_LITERAL(1e-10), SYN_LITERAL(10000.0)) \
    X(wheel_diameter_inertia_kgm2, SYN_BAD_ROBOT_WHEEL_DIAMETER_INERTIA_KGM2, within, SYN_LITERAL(1e-10), SYN_LITERAL(10000.0)) \
    X(com_offset_m, SYN_BAD_ROBOT_COM_OFFSET_M, within, SYN_LITERAL(1e-06), SYN_LITERAL(100.0)) \
    X(wheel_radius_m, SYN_BAD_ROBOT_WHEEL_RADIUS_M, within, SYN_LITERAL(0.0001), SYN_LITERAL(10.0)) \
    X(half_track_m, SYN_BAD_ROBOT_HALF_TRACK_M, within, SYN_LITERAL(0.0001), SYN_LITERAL(100.0)) \
    X(max_wheel_torque_Nm, SYN_BAD_ROBOT_MAX_WHEEL_TORQUE_NM, within_or_inf, SYN_LITERAL(1e-06), SYN_LITERAL(1000000.0))

/* The Coulomb feedforward's smooth sign, tanh(phi' / this) of a wheel speed phi'
 * [rad/s] (models.COULOMB_SMOOTHING_RAD_S). */
#define SYN_COULOMB_SMOOTHING_RAD_S SYN_LITERAL(0.1)

#endif /* SYNTRACK_KINDS_H */
