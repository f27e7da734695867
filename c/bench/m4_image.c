/* A minimal Cortex-M4F image (newlib, nosys) to measure what the controller adds to flash:
 * built with -DWITH_SYN it configures a controller and runs one step per "timer tick" on
 * inputs read from volatile memory (as from encoders and a planner); built without, the same
 * loop does nothing. The difference of the two images' text is the controller's flash, the
 * one libm function it calls (floorf: its sine, cosine and tanh are its own, syn_math.h)
 * included; the reference generators are left out (a robot's planner gives the reference). */
#include "syntrack.h"

volatile float sink_Nm;
volatile float encoder_in[5];
volatile float planner_in[7];

int main(void)
{
#ifdef WITH_SYN
    static syn_controller_t ctl;
    /* as syntrack_config.h gives it (syntrack export-c paper-eight) */
    static const syn_config_t config = {
        .kind = SYN_KIND_SYNERGETIC, .dt_s = 0.005f, .k_x = 2.8f, .k_y = 0.1f, .k_theta = 0.1f,
        .derivative = SYN_DERIVATIVE_ANALYTIC, .synergetic.T_v_s = 0.1f,
        .synergetic.T_omega_s = 0.1f, .model.chassis_mass_kg = 26.0f,
        .model.com_offset_m = 0.05f, .model.wheel_radius_m = 0.0975f,
        .model.half_track_m = 0.164f, .model.linear_inertia_kg = 27.525969756738988f,
        .model.angular_inertia_kgm2 = 0.8404424825772518f,
        .model.max_wheel_torque_Nm = 10.0f, .shaping.enabled = 1,
        .shaping.max_speed_m_s = 3.51f, .shaping.max_turn_rate_rad_s = 2.0f,
        .shaping.max_accel_m_s2 = 2.2f, .shaping.max_angular_accel_rad_s2 = 20.0f,
        .shaping.bandwidth_rad_s = 100.0f, .shaping.max_lateral_accel_m_s2 = 4.0f,
        .max_wheel_torque_Nm = 10.0f};
    syn_reference_t ref;
    syn_measurement_t meas;
    syn_output_t out;
    if (syn_init(&ctl, &config) != SYN_OK) {
        return 1;
    }
    for (;;) {
        ref.x_m = planner_in[0];
        ref.y_m = planner_in[1];
        ref.theta_rad = planner_in[2];
        ref.v_m_s = planner_in[3];
        ref.omega_rad_s = planner_in[4];
        ref.dv_m_s2 = planner_in[5];
        ref.domega_rad_s2 = planner_in[6];
        meas.x_m = encoder_in[0];
        meas.y_m = encoder_in[1];
        meas.theta_rad = encoder_in[2];
        meas.v_m_s = encoder_in[3];
        meas.omega_rad_s = encoder_in[4];
        (void)syn_step(&ctl, &ref, &meas, &out);
        sink_Nm = out.tau_right_Nm + out.tau_left_Nm;
    }
#else
    for (;;) {
        sink_Nm = encoder_in[0] + encoder_in[1];
    }
#endif
}
