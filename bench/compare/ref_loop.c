/* Hand-written exact ZOH/FOH stepping of a 4-state LTI system: the hardware reference for
 * flexarm's simulation loop (bench/compare, run by hand). Reads Phi (4x4, row-major), Gb, Ge
 * (4) from argv-free stdin text, runs N steps with a ramp input, prints ns/step for the scalar
 * loop and ns/step/simulation for 8-lane structure-of-arrays loops (shared matrices, and each
 * lane with its own matrices as in a sweep). Every lane's result is read, so none is optimised away. */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

#define LANES 8

int main(void) {
    double P[16], gb[4], ge[4];
    for (int i = 0; i < 16; i++) if (scanf("%lf", &P[i]) != 1) return 1;
    for (int i = 0; i < 4; i++) if (scanf("%lf", &gb[i]) != 1) return 1;
    for (int i = 0; i < 4; i++) if (scanf("%lf", &ge[i]) != 1) return 1;
    const int N = 5000, REP = 400;
    double *u = malloc(sizeof(double) * (N + 1));
    double *y = malloc(sizeof(double) * (N + 1));
    for (int k = 0; k <= N; k++) u[k] = 0.001 * k;
    double best = 1e30, sink = 0;
    for (int r = 0; r < REP; r++) {
        double t0 = now();
        double x0 = 0, x1 = 0, x2 = 0, x3 = 0;
        for (int k = 0; k < N; k++) {
            double a = u[k], b = u[k + 1];
            double n0 = P[0] * x0 + P[1] * x1 + P[2] * x2 + P[3] * x3 + gb[0] * a + ge[0] * b;
            double n1 = P[4] * x0 + P[5] * x1 + P[6] * x2 + P[7] * x3 + gb[1] * a + ge[1] * b;
            double n2 = P[8] * x0 + P[9] * x1 + P[10] * x2 + P[11] * x3 + gb[2] * a + ge[2] * b;
            double n3 = P[12] * x0 + P[13] * x1 + P[14] * x2 + P[15] * x3 + gb[3] * a + ge[3] * b;
            x0 = n0; x1 = n1; x2 = n2; x3 = n3;
            y[k + 1] = x2;
        }
        double dt = now() - t0;
        sink += y[N];
        if (dt < best) best = dt;
    }
    printf("{\"scalar_ns_per_step\": %.4f, ", best / N * 1e9);
    /* 8 simulations side by side: lane j has its own input scale. */
    double X[4][LANES], NX[4][LANES], s[LANES];
    for (int j = 0; j < LANES; j++) s[j] = 1.0 + 0.1 * j;
    best = 1e30;
    for (int r = 0; r < REP / 4; r++) {
        for (int i = 0; i < 4; i++) for (int j = 0; j < LANES; j++) X[i][j] = 0;
        double t0 = now();
        for (int k = 0; k < N; k++) {
            double a = u[k], b = u[k + 1];
            for (int i = 0; i < 4; i++)
                for (int j = 0; j < LANES; j++)
                    NX[i][j] = P[4 * i] * X[0][j] + P[4 * i + 1] * X[1][j] + P[4 * i + 2] * X[2][j] +
                               P[4 * i + 3] * X[3][j] + (gb[i] * a + ge[i] * b) * s[j];
            for (int i = 0; i < 4; i++) for (int j = 0; j < LANES; j++) X[i][j] = NX[i][j];
        }
        double dt = now() - t0;
        for (int i = 0; i < 4; i++) for (int j = 0; j < LANES; j++) sink += X[i][j];
        if (dt < best) best = dt;
    }
    printf("\"lanes8_ns_per_step_per_sim\": %.4f, ", best / N / LANES * 1e9);
    /* 8 simulations side by side, each with its own matrices (what a parameter sweep needs). */
    double PL[16][LANES], GBL[4][LANES], GEL[4][LANES];
    for (int i = 0; i < 16; i++) for (int j = 0; j < LANES; j++) PL[i][j] = P[i] * (1.0 + 1e-6 * j);
    for (int i = 0; i < 4; i++) for (int j = 0; j < LANES; j++) { GBL[i][j] = gb[i]; GEL[i][j] = ge[i]; }
    best = 1e30;
    for (int r = 0; r < REP / 4; r++) {
        for (int i = 0; i < 4; i++) for (int j = 0; j < LANES; j++) X[i][j] = 0;
        double t0 = now();
        for (int k = 0; k < N; k++) {
            double a = u[k], b = u[k + 1];
            double x0[LANES], x1[LANES], x2[LANES], x3[LANES];
            for (int j = 0; j < LANES; j++) { x0[j] = X[0][j]; x1[j] = X[1][j]; x2[j] = X[2][j]; x3[j] = X[3][j]; }
            for (int i = 0; i < 4; i++)
                for (int j = 0; j < LANES; j++)
                    X[i][j] = PL[4 * i][j] * x0[j] + PL[4 * i + 1][j] * x1[j] + PL[4 * i + 2][j] * x2[j] +
                              PL[4 * i + 3][j] * x3[j] + GBL[i][j] * a + GEL[i][j] * b;
        }
        double dt = now() - t0;
        for (int i = 0; i < 4; i++) for (int j = 0; j < LANES; j++) sink += X[i][j];
        if (dt < best) best = dt;
    }
    printf("\"lanes8_own_matrices_ns_per_step_per_sim\": %.4f, \"sink\": %g}\n", best / N / LANES * 1e9, sink);
    free(u); free(y);
    return 0;
}
