/* Internal: the <math.h> functions and constants at the precision of syn_real_t. */
#ifndef SYN_MATH_H
#define SYN_MATH_H

#include "syntrack.h"

#if SYN_SINGLE
#define SYN_COS cosf
#define SYN_SIN sinf
#define SYN_FLOOR floorf
#define SYN_TANH tanhf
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

#endif
