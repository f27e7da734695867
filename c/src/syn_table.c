/*
 * The lookup of a sampled reference table (syntrack_table.h): a copy of row k, or of the row
 * the table's end rule maps k to. No arithmetic on the values, so a double build returns the
 * simulator's samples bit for bit.
 */
#include "syntrack_table.h"

syn_status_t syn_reference_table_at(const syn_reference_table_t *table, unsigned long k,
                                    syn_reference_t *reference)
{
    unsigned long n, row = k;
    syn_status_t status = SYN_OK;
    if (table == 0 || reference == 0 || table->samples == 0 || table->n_samples == 0u) {
        return SYN_BAD_POINTER;
    }
    n = table->n_samples;
    if (table->end == SYN_TABLE_END_LOOP && table->loop_start >= n) {
        return SYN_BAD_POINTER; /* no steady lap in the table: malformed */
    }
    if (k >= n) {
        if (table->end == SYN_TABLE_END_LOOP) {
            row = table->loop_start + (k - table->loop_start) % (n - table->loop_start);
        } else {
            row = n - 1u;
            if (table->end != SYN_TABLE_END_REST) {
                status = SYN_TABLE_PAST_END;
            }
        }
    }
    *reference = table->samples[row];
    return status;
}
