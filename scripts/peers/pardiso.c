/* MKL PARDISO on a Matrix Market lower triangle (as `fem modal --mtx DIR` writes K.mtx):
 * METIS ordering, SPD (mtype 2) or symmetric indefinite (mtype -2, a shift's inertia).
 * Prints the analysis, four numeric factorisations and three 6-column solves.
 * Built and run by scripts/peer_solvers; not part of CI. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "mkl_pardiso.h"
#include "mkl_service.h"
#include "mkl_types.h"

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: pardiso K.mtx [mtype]\n");
        return 2;
    }
    FILE *f = fopen(argv[1], "r");
    if (!f) { perror(argv[1]); return 1; }
    char line[512];
    do {
        if (!fgets(line, sizeof line, f)) { fprintf(stderr, "no size line\n"); return 1; }
    } while (line[0] == '%');
    long n, m, nz;
    sscanf(line, "%ld %ld %ld", &n, &m, &nz);
    /* the lower triangle's (i, j), i >= j, is the upper triangle's row j, column i */
    int *ri = malloc(sizeof(int) * nz), *ci = malloc(sizeof(int) * nz);
    double *v = malloc(sizeof(double) * nz);
    for (long k = 0; k < nz; k++) {
        int i, j;
        double x;
        if (fscanf(f, "%d %d %lf", &i, &j, &x) != 3) { fprintf(stderr, "bad entry %ld\n", k); return 1; }
        ri[k] = j; ci[k] = i; v[k] = x;
    }
    fclose(f);
    /* one-based CSR of the upper triangle, columns sorted within each row */
    MKL_INT *ia = calloc(n + 2, sizeof(MKL_INT)), *ja = malloc(sizeof(MKL_INT) * nz);
    double *a = malloc(sizeof(double) * nz);
    for (long k = 0; k < nz; k++) ia[ri[k]]++;
    MKL_INT s = 1;
    for (long r = 1; r <= n; r++) { MKL_INT c = ia[r]; ia[r] = s; s += c; }
    ia[n + 1] = s;
    MKL_INT *pos = malloc(sizeof(MKL_INT) * (n + 2));
    memcpy(pos, ia, sizeof(MKL_INT) * (n + 2));
    for (long k = 0; k < nz; k++) { MKL_INT p = pos[ri[k]]++ - 1; ja[p] = ci[k]; a[p] = v[k]; }
    for (long r = 1; r <= n; r++)
        for (MKL_INT p = ia[r]; p < ia[r + 1] - 1; p++) {
            MKL_INT cj = ja[p]; double cv = a[p]; MKL_INT q = p - 1;
            while (q >= ia[r] - 1 && ja[q] > cj) { ja[q + 1] = ja[q]; a[q + 1] = a[q]; q--; }
            ja[q + 1] = cj; a[q + 1] = cv;
        }
    void *pt[64] = {0};
    MKL_INT iparm[64] = {0};
    MKL_INT mtype = argc > 2 ? atoi(argv[2]) : 2, nrhs = 6, maxfct = 1, mnum = 1, phase, error = 0,
            msglvl = 0, nn = n, idum;
    pardisoinit(pt, &mtype, iparm);
    iparm[1] = 2;   /* METIS nested dissection */
    iparm[17] = -1; /* report nnz(L) */
    iparm[18] = -1; /* report Mflop */
    iparm[7] = 0;   /* no iterative refinement: one forward and one backward pass */
    double *b = malloc(sizeof(double) * n * nrhs), *x = malloc(sizeof(double) * n * nrhs);
    for (long i = 0; i < n * nrhs; i++) b[i] = (double)((i * 7) % 17) - 8.0;
    double t0 = now();
    phase = 11;
    pardiso(pt, &maxfct, &mnum, &mtype, &phase, &nn, a, ia + 1, ja, &idum, &nrhs, iparm, &msglvl, b, x, &error);
    printf("pardiso mtype %d, %d threads: analysis %.3f s (error %d), nnz(L) %lld, %.3g flop\n",
           (int)mtype, mkl_get_max_threads(), now() - t0, (int)error, (long long)iparm[17],
           iparm[18] * 1e6);
    for (int r = 0; r < 4; r++) {
        t0 = now();
        phase = 22;
        pardiso(pt, &maxfct, &mnum, &mtype, &phase, &nn, a, ia + 1, ja, &idum, &nrhs, iparm, &msglvl, b, x, &error);
        double t = now() - t0;
        printf("  factorisation %.3f s (%.1f GFLOP/s, error %d, negative pivots %lld)\n", t,
               iparm[18] * 1e6 / t / 1e9, (int)error, (long long)iparm[22]);
    }
    for (int r = 0; r < 3; r++) {
        t0 = now();
        phase = 33;
        pardiso(pt, &maxfct, &mnum, &mtype, &phase, &nn, a, ia + 1, ja, &idum, &nrhs, iparm, &msglvl, b, x, &error);
        printf("  6-column solve %.1f ms (error %d, refinement steps %lld)\n", (now() - t0) * 1e3,
               (int)error, (long long)iparm[6]);
    }
    phase = -1;
    pardiso(pt, &maxfct, &mnum, &mtype, &phase, &nn, a, ia + 1, ja, &idum, &nrhs, iparm, &msglvl, b, x, &error);
    return 0;
}
