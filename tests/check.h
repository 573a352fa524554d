/* check.h - the one assertion of the C tests: CHECK(cond, fmt, ...) reports
 * file:line, the failed condition and a message, counts the failure in
 * check_failures and goes on, so one run shows every failure. A test program
 * defines `int check_failures;` once and exits non-zero when it is not 0. */
#ifndef BCT_TEST_CHECK_H
#define BCT_TEST_CHECK_H

#include <stdio.h>

extern int check_failures;

#define CHECK(cond, ...)                                                        \
    do {                                                                        \
        if (!(cond)) {                                                          \
            fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);     \
            fprintf(stderr, __VA_ARGS__);                                       \
            fputc('\n', stderr);                                                \
            check_failures++;                                                   \
        }                                                                       \
    } while (0)

#endif
