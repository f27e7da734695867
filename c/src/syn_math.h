/* Internal: the <math.h> functions and constants at the precision of syn_real_t, and the clip
 * the laws share (models.saturate). The float build has sine, cosine and tanh of its own
 * (syn_sinf, syn_cosf, syn_tanhf below) for the arguments it gives them: no libm trigonometry,
 * so newlib's argument reduction (and its 632 B of stack) is not linked at all, nor tanhf and
 * its expm1f. */
#ifndef SYN_MATH_H
#define SYN_MATH_H

#include "syntrack.h"

#if SYN_SINGLE
#define SYN_COS syn_cosf
#define SYN_SIN syn_sinf
#define SYN_FLOOR floorf
#define SYN_TANH syn_tanhf
#define SYN_FABS fabsf
#define SYN_ATAN2 atan2f
#define SYN_HYPOT hypotf
#else
#define SYN_COS cos
#define SYN_SIN sin
#define SYN_FLOOR floor
#define SYN_TANH tanh
#define SYN_FABS fabs
#define SYN_ATAN2 atan2
#define SYN_HYPOT hypot
#endif

#define SYN_K(x) ((syn_real_t)(x))
#define SYN_PI SYN_K(3.141592653589793238462643383279502884)
#define SYN_TWO_PI SYN_K(6.283185307179586476925286766559005768)  /* 2 pi, rounded once */

/* models.saturate: clip to [-limit, limit]; INFINITY leaves the value */
static inline syn_real_t saturate(syn_real_t value, syn_real_t limit)
{
    if (value > limit) {
        return limit;
    }
    if (value < -limit) {
        return -limit;
    }
    return value;
}

#if SYN_SINGLE
/* The simulator's poly path (poly_trig.sincos_poly: fdlibm's __kernel_sin and __kernel_cos on
 * [-pi/4, pi/4] after a Cody-Waite reduction by pi/2), in float: the kernels' coefficients
 * rounded to float (fdlibm's k_sinf.c, k_cosf.c) and a two-part pi/2 whose first part has 17
 * bits, so n pi/2 is exact: within 2 ulp of sinf, cosf for |x| <= 200 rad; the library's
 * arguments are within [-pi, pi]. */
#define SYN_PIO2_HI 1.5707855225e+00f  /* pi/2, its first 17 bits */
#define SYN_PIO2_LO 1.0804334124e-05f  /* pi/2 - SYN_PIO2_HI */
#define SYN_TWO_OVER_PI 6.3661974669e-01f

/* x reduced to [-pi/4, pi/4] and its quadrant n (x = n pi/2 + r) */
static inline float syn_reduce_pio2(float x, int *quadrant)
{
    float n = floorf(x * SYN_TWO_OVER_PI + 0.5f);
    *quadrant = (int)n;
    return (x - n * SYN_PIO2_HI) - n * SYN_PIO2_LO;
}

static inline float syn_kernel_sinf(float x) /* fdlibm __kernel_sinf, |x| <= pi/4 */
{
    float z = x * x;
    float r = 8.3333337680e-03f
              + z * (-1.9841270114e-04f
                     + z * (2.7557314297e-06f + z * (-2.5050759689e-08f + z * 1.5896910177e-10f)));
    return x + z * x * (-1.6666667163e-01f + z * r);
}

static inline float syn_kernel_cosf(float x) /* fdlibm __kernel_cosf, |x| <= pi/4 */
{
    float z = x * x;
    float r = z * (4.1666667908e-02f
                   + z * (-1.3888889225e-03f
                          + z * (2.4801587642e-05f
                                 + z * (-2.7557314297e-07f
                                        + z * (2.0875723372e-09f + z * -1.1359647598e-11f)))));
    float hz = 0.5f * z;
    float w = 1.0f - hz;
    return w + (((1.0f - w) - hz) + z * r);
}

static inline float syn_sinf(float x)
{
    int n;
    float r = syn_reduce_pio2(x, &n);
    switch (n & 3) {
    case 0: return syn_kernel_sinf(r);
    case 1: return syn_kernel_cosf(r);
    case 2: return -syn_kernel_sinf(r);
    default: return -syn_kernel_cosf(r);
    }
}

static inline float syn_cosf(float x)
{
    int n;
    float r = syn_reduce_pio2(x, &n);
    switch (n & 3) {
    case 0: return syn_kernel_cosf(r);
    case 1: return -syn_kernel_sinf(r);
    case 2: return -syn_kernel_cosf(r);
    default: return syn_kernel_sinf(r);
    }
}

/* expm1(y) for 0 <= y <= 18: y = k ln 2 + r with |r| <= ln 2 / 2 (a two-part ln 2, exact for
 * k <= 26), expm1(r) by its Taylor series to r^8 (within 2e-8 relative), then
 * 2^k (expm1(r) + 1) - 1 */
static inline float syn_expm1f(float y)
{
    float k = floorf(y * 1.4426950216e+00f + 0.5f);
    float r = (y - k * 6.9313812256e-01f) - k * 9.0580006145e-06f; /* ln 2: 16 bits + rest */
    float e = r * (1.0f + r * (0.5f + r * (1.6666667163e-01f + r * (4.1666667908e-02f
              + r * (8.3333337680e-03f + r * (1.3888889225e-03f + r * (1.9841270114e-04f
              + r * 2.4801587642e-05f)))))));
    return k == 0.0f ? e : (float)(1u << (unsigned)k) * (e + 1.0f) - 1.0f;
}

/* tanh x = expm1(2|x|) / (expm1(2|x|) + 2), its sign x's; +-1 from |x| = 9 (as tanhf) */
static inline float syn_tanhf(float x)
{
    float a = fabsf(x), t;
    if (!(a < 9.0f)) {
        return a != a ? x : (x < 0.0f ? -1.0f : 1.0f);
    }
    t = syn_expm1f(2.0f * a);
    t = t / (t + 2.0f);
    return x < 0.0f ? -t : t;
}
#endif

#endif
