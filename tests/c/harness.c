/* Test and benchmark harness for a header written by ngpca-studio export (included as
   "model.h"). Usage:
     harness rollout N REVERSE X0... [P_D...]
                                       N + 1 positions of the identity-plant rollout, each with
                                       its winner and step seconds (optionally moved by P_D)
     harness complete                  per stdin line "p_1 .. p_d known_1 .. known_d": z, winner
     harness time N X0...              seconds per predict + observe step over N steps
     harness sizes                     sizeof(ngpca_reproducer)                                */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "model.h"

static void read_point(char **argv, ngpca_real x[NGPCA_POINT])
{
    int i;
    for (i = 0; i < NGPCA_POINT; ++i) x[i] = (ngpca_real)strtod(argv[i], NULL);
}

static int rollout(long n, int reverse, char **argv, int moved)
{
    ngpca_reproducer r;
    ngpca_real x[NGPCA_POINT], offset[NGPCA_POINT];
    long step;
    int i;
    read_point(argv, x);
    ngpca_reproducer_init(&r, x, reverse);
    if (moved) {
        read_point(argv + NGPCA_POINT, offset);
        ngpca_reproducer_set_offset(&r, offset);
    }
    for (step = 0; step <= n; ++step) {
        int winner = step ? ngpca_reproducer_predict(&r, x) : -1;
        if (step) ngpca_reproducer_observe(&r, x);
        for (i = 0; i < NGPCA_POINT; ++i) printf("%.17g ", (double)x[i]);
        printf("%d %.17g\n", winner, step ? (double)ngpca_step_seconds(&r, winner) : 0.0);
    }
    return 0;
}

static int complete(void)
{
    ngpca_real p[NGPCA_DIM], z[NGPCA_DIM];
    unsigned char known[NGPCA_DIM];
    double value;
    int i, flag;
    for (;;) {
        for (i = 0; i < NGPCA_DIM; ++i) {
            if (scanf("%lf", &value) != 1) return 0;
            p[i] = (ngpca_real)value;
        }
        for (i = 0; i < NGPCA_DIM; ++i) {
            if (scanf("%d", &flag) != 1) return 1;
            known[i] = (unsigned char)flag;
        }
        flag = ngpca_complete(p, known, z);
        for (i = 0; i < NGPCA_DIM; ++i) printf("%.17g ", (double)z[i]);
        printf("%d\n", flag);
    }
}

static int timing(long n, char **argv)
{
    ngpca_reproducer r;
    ngpca_real x[NGPCA_POINT];
    volatile int sink = 0;
    clock_t start;
    long step;
    read_point(argv, x);
    ngpca_reproducer_init(&r, x, 0);
    start = clock();
    for (step = 0; step < n; ++step) {
        sink += ngpca_reproducer_predict(&r, x);
        ngpca_reproducer_observe(&r, x);
    }
    printf("%.9g\n", (double)(clock() - start) / CLOCKS_PER_SEC / (double)n);
    return sink < 0;
}

int main(int argc, char **argv)
{
    if ((argc == 4 + NGPCA_POINT || argc == 4 + 2 * NGPCA_POINT) && !strcmp(argv[1], "rollout"))
        return rollout(atol(argv[2]), atoi(argv[3]), argv + 4, argc == 4 + 2 * NGPCA_POINT);
    if (argc == 2 && !strcmp(argv[1], "complete")) return complete();
    if (argc == 3 + NGPCA_POINT && !strcmp(argv[1], "time")) return timing(atol(argv[2]), argv + 3);
    if (argc == 2 && !strcmp(argv[1], "sizes")) {
        printf("%lu\n", (unsigned long)sizeof(ngpca_reproducer));
        return 0;
    }
    fprintf(stderr, "usage: harness rollout N REVERSE X0... [P_D...] | complete | time N X0... "
                    "| sizes\n");
    return 2;
}
