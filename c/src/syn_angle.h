/*
 * Headings of any size. The double build keeps the simulator's operations (kinematic.wrap_angle
 * of theta_r - theta; cos and sin of theta as it is), bit for bit, with the result put back in
 * (-pi, pi] where rounding leaves it a hair outside. The float build cannot subtract two large
 * float headings (1e6 rad has an ulp of 0.06 rad) nor reduce one by 2 pi in float: it reduces
 * each heading exactly in fixed point, as a fraction of a turn with 32 bits (x / (2 pi) with a
 * 64-bit 1 / (2 pi): exact to 2^-32 turn, 1.5e-9 rad, for |x| < 2^31 rad), subtracts the
 * fractions modulo one turn (unsigned arithmetic wraps exactly) and converts once to radians.
 * Headings already in [-pi, pi] take the simulator's float path, unchanged. Internal, included
 * by syn_controller.c only (static: a unity build that includes the library's .c files, such as
 * bench/plain_c/loop.c, needs no other file).
 */
#ifndef SYN_ANGLE_H
#define SYN_ANGLE_H

#include "syn_math.h"

/* kinematic.wrap_angle: a wrapped to (-pi, pi] */
static syn_real_t wrap_angle(syn_real_t a)
{
    syn_real_t w = a - SYN_TWO_PI * SYN_FLOOR((a + SYN_PI) / SYN_TWO_PI);
    if (w > SYN_PI) { /* rounding, only for |a| far beyond a turn: never in range */
        w -= SYN_TWO_PI;
    }
    return w <= -SYN_PI ? SYN_PI : w;
}

#if SYN_SINGLE
#include <stdint.h>
#include <string.h>

typedef char syn_float_is_32_bits_[sizeof(float) == 4 ? 1 : -1];

#define TURN_HI 0x28BE60DBu /* floor(2^64 / (2 pi)) = 0x28BE60DB9391054A: 1 / (2 pi) in Q64 */
#define TURN_LO 0x9391054Au
#define RAD_PER_TURN_Q32 SYN_K(1.46291807926715968105e-9) /* 2 pi / 2^32 */

/* x / (2 pi) modulo one turn, in units of 2^-32 turn (x finite) */
static uint32_t turns_q32(float x)
{
    uint32_t bits, mantissa, turns;
    int exponent, shift;
    uint64_t high, mid, low, top, bottom;
    memcpy(&bits, &x, sizeof bits);
    exponent = (int)((bits >> 23) & 0xFFu);
    mantissa = bits & 0x7FFFFFu;
    if (exponent == 0) { /* subnormal: m 2^-149 */
        exponent = 1;
    } else {
        mantissa |= 0x800000u;
    }
    /* |x| = m 2^(e - 150); turns 2^32 = m K 2^(e - 150 - 64 + 32) with K = 2^64 / (2 pi) */
    high = (uint64_t)mantissa * TURN_HI; /* m K = high 2^32 + low, a 96-bit number */
    low = (uint64_t)mantissa * TURN_LO;
    mid = (low >> 32) + (high & 0xFFFFFFFFu);
    top = (high >> 32) + (mid >> 32);                 /* bits 64 .. 95 */
    bottom = (mid << 32) | (low & 0xFFFFFFFFu);       /* bits 0 .. 63 */
    shift = 182 - exponent;                           /* turns 2^32 = m K / 2^shift */
    if (shift <= 0) { /* |x| >= 2^31 rad: the 64 bits of 1 / (2 pi) are no longer enough */
        turns = shift > -32 ? (uint32_t)(bottom << -shift) : 0u;
    } else if (shift < 64) {
        turns = (uint32_t)((bottom >> shift) | (top << (64 - shift)));
    } else if (shift < 96) {
        turns = (uint32_t)(top >> (shift - 64));
    } else {
        turns = 0u;
    }
    return (bits >> 31) ? 0u - turns : turns;
}

/* a fraction of a turn (2^-32 turn units, modulo one turn) as an angle in (-pi, pi] */
static float turns_to_rad(uint32_t turns)
{
    int32_t signed_turns = turns <= 0x7FFFFFFFu ? (int32_t)turns
                                                : -(int32_t)(0xFFFFFFFFu - turns) - 1;
    float a = (float)signed_turns * RAD_PER_TURN_Q32;
    return a <= -SYN_PI ? SYN_PI : a;
}
#endif

/* e_theta = theta_r - theta wrapped to (-pi, pi] (kinematic.wrap_angle): in double the
 * simulator's rounding, in float exact to 2^-32 turn for |theta| up to 2^31 rad */
static syn_real_t heading_error(syn_real_t theta_r_rad, syn_real_t theta_rad)
{
#if SYN_SINGLE
    if (!(SYN_FABS(theta_r_rad) <= SYN_PI && SYN_FABS(theta_rad) <= SYN_PI)) {
        return turns_to_rad(turns_q32(theta_r_rad) - turns_q32(theta_rad));
    }
#endif
    return wrap_angle(theta_r_rad - theta_rad);
}

/* theta itself (double: the simulator's argument of cos and sin), or in the float build theta
 * reduced to [-pi, pi] (unchanged where it is already), so sinf/cosf never see a large angle */
static syn_real_t heading_reduced(syn_real_t theta_rad)
{
#if SYN_SINGLE
    if (!(SYN_FABS(theta_rad) <= SYN_PI)) {
        return turns_to_rad(turns_q32(theta_rad));
    }
#endif
    return theta_rad;
}

#endif
