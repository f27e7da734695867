/* Internal: what the library's files share beyond <math.h> (syn_math.h). Not for callers. */
#ifndef SYN_INTERNAL_H
#define SYN_INTERNAL_H

#include "syntrack.h"

/* 1 for a kind of syn_kind_t's (syn_config.c) */
int syn_known_kind_(syn_kind_t kind);

/* e_theta = theta_r - theta wrapped to (-pi, pi] (kinematic.wrap_angle; syn_angle.c). The
 * double build computes the simulator's rounding; the float build is exact to 2^-32 turn for
 * |theta| up to 2^31 rad. */
syn_real_t syn_heading_error_(syn_real_t theta_r_rad, syn_real_t theta_rad);

/* theta itself (double: the simulator's argument of cos and sin), or in the float build theta
 * reduced to [-pi, pi] (unchanged where it is already), so sinf/cosf never see a large angle */
syn_real_t syn_heading_reduced_(syn_real_t theta_rad);

#endif
