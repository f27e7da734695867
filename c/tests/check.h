/* The unit tests' report: check() prints PASS or FAIL and a line saying what, done() the
 * "N passed, N failed" line that `make -C c test` adds up (the runner prints the same). */
#ifndef SYN_TEST_CHECK_H
#define SYN_TEST_CHECK_H

#include <stdarg.h>
#include <stdio.h>

static int checks_passed, checks_failed;

static int check(int ok, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    if (ok) {
        checks_passed++;
    } else {
        checks_failed++;
        printf("FAIL ");
        vprintf(format, args);
        printf("\n");
    }
    va_end(args);
    return ok;
}

static int done(const char *what)
{
    printf("%s\n%d passed, %d failed\n", what, checks_passed, checks_failed);
    return checks_failed ? 1 : 0;
}

#endif
