/* Internal: what the library's files share beyond <math.h> (syn_math.h). Not for callers. */
#ifndef SYN_INTERNAL_H
#define SYN_INTERNAL_H

#include "syntrack.h"

/* 1 for a kind of syn_kind_t's compiled in (SYN_KINDS_ENABLED; syn_config.c) */
int syn_known_kind_(syn_kind_t kind);

#endif
