/* check.h - the io tests' assertion: report file:line and the failed
 * condition, count failures, keep going so one run shows every failure. */
#ifndef BCT_TEST_CHECK_H
#define BCT_TEST_CHECK_H

#include <stdio.h>

extern int check_failures;

#define CHECK(cond, ...)                                                     \
    do {                                                                     \
        if (!(cond)) {                                                       \
            fprintf(stderr, "%s:%d: CHECK(%s) failed: ", __FILE__, __LINE__, #cond); \
            fprintf(stderr, __VA_ARGS__);                                    \
            fputc('\n', stderr);                                             \
            check_failures++;                                                \
        }                                                                    \
    } while (0)

#endif
