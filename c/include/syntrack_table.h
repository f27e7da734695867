/*
 * syntrack: a reference sampled at the control rate, as `syntrack export-c` writes it
 * (syntrack_reference.h, docs/paths.md): one syn_reference_t per control period, row k the
 * simulator's reference at t_k = k dt_s (trajectories.reference_table), each value written
 * exactly as a double (a float build rounds each once).
 *
 * Use:
 *     #include "syntrack_reference.h"   (it includes this header)
 *     every dt_s:  status = syn_reference_table_at(&syntrack_reference_table, k, &reference);
 *                  then syn_step(&ctl, &reference, &measurement, &output).
 *
 * Past the last row the table's `end` says what k reads: SYN_TABLE_END_LOOP (a loop path)
 * wraps to loop_start + (k - loop_start) mod (n_samples - loop_start), the steady lap rounded to
 * whole control periods; SYN_TABLE_END_REST (an open path: at rest at its end) holds the last
 * row; SYN_TABLE_END_STOP (any other reference, sampled for the scenario's duration) writes
 * the last row and returns SYN_TABLE_PAST_END.
 *
 * No dynamic memory, no global state; reentrant. Depends on syntrack.h only.
 */
#ifndef SYNTRACK_TABLE_H
#define SYNTRACK_TABLE_H

#include "syntrack.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    SYN_TABLE_END_STOP = 0, /* past the end: the last row and SYN_TABLE_PAST_END */
    SYN_TABLE_END_REST = 1, /* past the end: the last row (the reference is at rest there) */
    SYN_TABLE_END_LOOP = 2  /* past the end: the steady lap again, from loop_start */
} syn_table_end_t;

typedef struct {
    const syn_reference_t *samples; /* n_samples rows, row k at t_k = k dt_s */
    unsigned long n_samples;        /* >= 1 */
    syn_real_t dt_s;                /* the control period the table was sampled at [s] */
    syn_table_end_t end;
    unsigned long loop_start;       /* SYN_TABLE_END_LOOP: the first row of the steady lap */
} syn_reference_table_t;

/* The reference of control step k (t_k = k dt_s) into *reference. SYN_BAD_POINTER (nothing
 * written) for a NULL pointer or an empty or malformed table; SYN_TABLE_PAST_END (the last row
 * written) for k past the end of a SYN_TABLE_END_STOP table; else SYN_OK. */
syn_status_t syn_reference_table_at(const syn_reference_table_t *table, unsigned long k,
                                    syn_reference_t *reference);

#ifdef __cplusplus
}
#endif

#endif /* SYNTRACK_TABLE_H */
